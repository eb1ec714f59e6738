//! InvertedPendulum and InvertedDoublePendulum (Gymnasium's `inverted_pendulum.xml` and
//! `inverted_double_pendulum.xml`).
use super::{num, Derived, Mjcf};

/// `pole_length` scales the pole (0.6 m) and its 1 mm tilt offset together, so the tilt angle
/// stays; `gear` scales the slider motor's gear (100), the control range stays ±3.
pub(crate) fn inverted_pendulum(pole_length: f64, gear: f64) -> Mjcf {
    let (tx, tz) = (0.001 * pole_length, 0.6 * pole_length);
    let (tx, tz, gear) = (num(tx), num(tz), num(100.0 * gear));
    let xml = format!(
        r#"<mujoco model="inverted_pendulum">
  <compiler inertiafromgeom="true"/>
  <default>
    <joint armature="0" damping="1" limited="true"/>
    <geom contype="0" friction="1 0.1 0.1"/>
    <motor ctrlrange="-3 3"/>
  </default>
  <option gravity="0 0 -9.81" integrator="RK4" timestep="0.02"/>
  <worldbody>
    <geom name="rail" pos="0 0 0" quat="0.707 0 0.707 0" size="0.02 1" type="capsule"/>
    <body name="cart" pos="0 0 0">
      <joint axis="1 0 0" limited="true" name="slider" pos="0 0 0" range="-1 1" type="slide"/>
      <geom name="cart" pos="0 0 0" quat="0.707 0 0.707 0" size="0.1 0.1" type="capsule"/>
      <site name="kp_cart" pos="0 0 0"/>
      <body name="pole" pos="0 0 0">
        <joint axis="0 1 0" name="hinge" pos="0 0 0" range="-90 90" type="hinge"/>
        <geom fromto="0 0 0 {tx} 0 {tz}" name="cpole" size="0.049 0.3" type="capsule"/>
        <site name="kp_pole_tip" pos="{tx} 0 {tz}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-3 3" gear="{gear}" joint="slider" name="slide"/>
  </actuator>
</mujoco>
"#
    );
    Mjcf {
        xml,
        derived: Derived::InvertedPendulum,
    }
}

/// `pole1_length`/`pole2_length` scale the poles (0.6 m each; pole 2 and the tip site move with
/// pole 1's end); `pole2_mass` scales the top pole's density (1000 kg/m³).
pub(crate) fn inverted_double_pendulum(
    pole1_length: f64,
    pole2_length: f64,
    pole2_mass: f64,
) -> Mjcf {
    let (l1, l2, rho2) = (
        num(0.6 * pole1_length),
        num(0.6 * pole2_length),
        num(1000.0 * pole2_mass),
    );
    let xml = format!(
        r#"<mujoco model="inverted_double_pendulum">
  <compiler inertiafromgeom="true"/>
  <default>
    <joint damping="0.05"/>
    <geom contype="0" friction="1 0.1 0.1"/>
  </default>
  <option gravity="1e-5 0 -9.81" integrator="RK4" timestep="0.01"/>
  <worldbody>
    <geom name="floor" pos="0 0 -3.0" size="40 40 40" type="plane"/>
    <geom name="rail" pos="0 0 0" quat="0.707 0 0.707 0" size="0.02 1" type="capsule"/>
    <body name="cart" pos="0 0 0">
      <joint axis="1 0 0" limited="true" margin="0.01" name="slider" pos="0 0 0" range="-1 1" type="slide"/>
      <geom name="cart" pos="0 0 0" quat="0.707 0 0.707 0" size="0.1 0.1" type="capsule"/>
      <body name="pole" pos="0 0 0">
        <joint axis="0 1 0" name="hinge" pos="0 0 0" type="hinge"/>
        <geom fromto="0 0 0 0 0 {l1}" name="cpole" size="0.045 0.3" type="capsule"/>
        <body name="pole2" pos="0 0 {l1}">
          <joint axis="0 1 0" name="hinge2" pos="0 0 0" type="hinge"/>
          <geom density="{rho2}" fromto="0 0 0 0 0 {l2}" name="cpole2" size="0.045 0.3" type="capsule"/>
          <site name="tip" pos="0 0 {l2}" size="0.01 0.01"/>
          <site name="kp_pole1_tip" pos="0 0 0"/>
          <site name="kp_pole2_tip" pos="0 0 {l2}"/>
        </body>
      </body>
      <site name="kp_cart" pos="0 0 0"/>
    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="500" joint="slider" name="slide"/>
  </actuator>
</mujoco>
"#
    );
    let height_scale = (pole1_length + pole2_length) / 2.0;
    Mjcf {
        xml,
        derived: Derived::InvertedDoublePendulum { height_scale },
    }
}
