//! Swimmer (Gymnasium's `swimmer.xml`): three capsules of radius 0.1 in a viscous medium.
//!
//! The root frame (the tracked point qpos[0:2]) sits at x1 = l1/2 behind the head's rear end, so
//! it stays at the centre of the middle segment at reset for every body length (0.5 at default,
//! as in Gymnasium). The fluid drag follows the geometry through MuJoCo's inertia-box model.
use super::{num, Derived, Mjcf};

/// `head_length`, `body_length`, `tail_length` factors on the three 1 m segments.
pub(crate) fn swimmer(head: f64, body: f64, tail: f64) -> Mjcf {
    let x1 = 0.5 * body;
    let (head_tip, x1s, ml1, ml2) = (num(x1 + head), num(x1), num(-body), num(-tail));
    let xml = format!(
        r#"<mujoco model="swimmer">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option density="4000" integrator="RK4" timestep="0.01" viscosity="0.1"/>
  <default>
    <geom conaffinity="0" condim="1" contype="0"/>
    <joint armature="0.1"/>
  </default>
  <worldbody>
    <geom condim="3" name="floor" pos="0 0 -0.1" size="40 40 0.1" type="plane"/>
    <body name="torso" pos="0 0 0">
      <geom density="1000" fromto="{head_tip} 0 0 {x1s} 0 0" size="0.1" type="capsule"/>
      <joint axis="1 0 0" name="slider1" pos="0 0 0" type="slide"/>
      <joint axis="0 1 0" name="slider2" pos="0 0 0" type="slide"/>
      <joint axis="0 0 1" name="free_body_rot" pos="0 0 0" type="hinge"/>
      <site name="kp_head_tip" pos="{head_tip} 0 0"/>
      <body name="mid" pos="{x1s} 0 0">
        <geom density="1000" fromto="0 0 0 {ml1} 0 0" size="0.1" type="capsule"/>
        <joint axis="0 0 1" limited="true" name="motor1_rot" pos="0 0 0" range="-100 100" type="hinge"/>
        <site name="kp_neck" pos="0 0 0"/>
        <body name="back" pos="{ml1} 0 0">
          <geom density="1000" fromto="0 0 0 {ml2} 0 0" size="0.1" type="capsule"/>
          <joint axis="0 0 1" limited="true" name="motor2_rot" pos="0 0 0" range="-100 100" type="hinge"/>
          <site name="kp_waist" pos="0 0 0"/>
          <site name="kp_tail_tip" pos="{ml2} 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="150.0" joint="motor1_rot"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="150.0" joint="motor2_rot"/>
  </actuator>
</mujoco>
"#
    );
    Mjcf {
        xml,
        derived: Derived::Swimmer,
    }
}
