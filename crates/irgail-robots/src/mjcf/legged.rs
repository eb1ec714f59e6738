//! Hopper and Walker2d (Gymnasium's `hopper.xml` and `walker2d_v5.xml`, local coordinates).
//!
//! Lengths at default: torso T = 0.4, thigh H = 0.45, leg (shank) L = 0.5; the ankle sits
//! a = 0.1 above the foot's bottom plus the 0.04 clearance, so the torso centre starts at
//! z0 = a + L + H + T/2 = 1.25. Scaling a link moves everything below it; z0 (and the `rootz`
//! reference, so that qpos[1] stays the absolute torso height) follows, which keeps every foot's
//! bottom 0.04 above the floor. Healthy height bounds scale with z0 / 1.25.
use super::{num, Derived, Mjcf};

/// Literal values of Gymnasium's local-coordinate export, used unchanged at scale 1.
const TORSO_HALF: f64 = 0.19999999999999996;
const THIGH_HALF: f64 = 0.22500000000000003;
const THIGH_GEOM_Z: f64 = -0.2250000000000001;
const LEG_BODY_Z: f64 = -0.7000000000000001;
const LEG_HALF: f64 = 0.25;
const FOOT_BODY_Z: f64 = -0.35;

/// Positions along the leg chain for link factors (torso, thigh, leg). Offsets are written as
/// default + change so that the default reproduces Gymnasium's literals bit for bit.
struct Chain {
    z0: f64,
    torso_half: f64,
    thigh_half: f64,
    thigh_geom_z: f64,
    leg_body_z: f64,
    leg_half: f64,
    foot_body_z: f64,
}

impl Chain {
    fn new(s_torso: f64, s_thigh: f64, s_leg: f64) -> Self {
        let (d_t, d_h, d_l) = (s_torso - 1.0, s_thigh - 1.0, s_leg - 1.0);
        Self {
            z0: 1.25 + 0.2 * d_t + 0.45 * d_h + 0.5 * d_l,
            torso_half: TORSO_HALF * s_torso,
            thigh_half: THIGH_HALF * s_thigh,
            thigh_geom_z: THIGH_GEOM_Z * s_thigh,
            leg_body_z: LEG_BODY_Z - 0.45 * d_h - 0.25 * d_l,
            leg_half: LEG_HALF * s_leg,
            foot_body_z: FOOT_BODY_Z - 0.25 * d_l,
        }
    }

    fn root_joints(&self) -> String {
        let (z0, mz0) = (num(self.z0), num(-self.z0));
        format!(
            r#"      <joint armature="0" axis="1 0 0" damping="0" limited="false" name="rootx" pos="0 0 {mz0}" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 0 1" damping="0" limited="false" name="rootz" pos="0 0 {mz0}" ref="{z0}" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 1 0" damping="0" limited="false" name="rooty" pos="0 0 0" stiffness="0" type="hinge"/>"#
        )
    }

    /// One leg: thigh, leg and foot bodies with their joints, geoms and keypoint sites.
    /// `foot` is the foot body's x offset, foot joint and foot geom (Hopper and Walker differ).
    fn leg(&self, suffix: &str, thigh_r: &str, leg_r: &str, foot: &Foot) -> String {
        let (hh, tgz, lbz, lh, fbz) = (
            num(self.thigh_half),
            num(self.thigh_geom_z),
            num(self.leg_body_z),
            num(self.leg_half),
            num(self.foot_body_z),
        );
        let mth = num(-self.torso_half);
        let Foot {
            body_x,
            joint_x,
            geom_x,
            half,
            friction,
            heel_x,
            toe_x,
            r,
        } = foot;
        let (s, side) = (suffix, suffix);
        let heel_site = match heel_x {
            Some(hx) => {
                format!("\n              <site name=\"kp_heel{side}\" pos=\"{hx} 0 0.1\"/>")
            }
            None => String::new(),
        };
        format!(
            r#"      <body name="thigh{s}" pos="0 0 {mth}">
        <joint axis="0 -1 0" name="thigh{s}_joint" pos="0 0 0" range="-150 0" type="hinge"/>
        <geom friction="0.9" pos="0 0 {tgz}" name="thigh{s}_geom" size="{thigh_r} {hh}" type="capsule"/>
        <body name="leg{s}" pos="0 0 {lbz}">
          <joint axis="0 -1 0" name="leg{s}_joint" pos="0 0 {lh}" range="-150 0" type="hinge"/>
          <geom friction="0.9" name="leg{s}_geom" size="{leg_r} {lh}" type="capsule"/>
          <site name="kp_knee{side}" pos="0 0 {lh}"/>
          <body name="foot{s}" pos="{body_x} 0 {fbz}">
            <joint axis="0 -1 0" name="foot{s}_joint" pos="{joint_x} 0 0.1" range="-45 45" type="hinge"/>
            <geom friction="{friction}" pos="{geom_x} 0 0.1" quat="0.70710678118654757 0 -0.70710678118654746 0" name="foot{s}_geom" size="{r} {half}" type="capsule"/>
            <site name="kp_ankle{side}" pos="{joint_x} 0 0.1"/>{heel_site}
            <site name="kp_toe{side}" pos="{toe_x} 0 0.1"/>
          </body>
        </body>
      </body>
"#
        )
    }
}

struct Foot {
    body_x: &'static str,
    joint_x: &'static str,
    geom_x: &'static str,
    half: &'static str,
    friction: &'static str,
    heel_x: Option<&'static str>,
    toe_x: &'static str,
    r: &'static str,
}

const HOPPER_FOOT: Foot = Foot {
    body_x: "0.13",
    joint_x: "-0.13",
    geom_x: "-0.065",
    half: "0.195",
    friction: "2.0",
    heel_x: Some("-0.26"),
    toe_x: "0.13",
    r: "0.06",
};

const WALKER_FOOT: Foot = Foot {
    body_x: "0.2",
    joint_x: "-0.2",
    geom_x: "-0.1",
    half: "0.1",
    friction: "1.9",
    heel_x: None,
    toe_x: "0.0",
    r: "0.06",
};

/// Hopper: `torso_length` and `thigh_length` factors (the leg keeps its length).
pub(crate) fn hopper(torso_length: f64, thigh_length: f64) -> Mjcf {
    let ch = Chain::new(torso_length, thigh_length, 1.0);
    let (z0, th, pth) = (num(ch.z0), num(ch.torso_half), num(ch.torso_half));
    let (roots, leg) = (ch.root_joints(), ch.leg("", "0.05", "0.04", &HOPPER_FOOT));
    let xml = format!(
        r#"<mujoco model="hopper">
  <compiler angle="degree" inertiafromgeom="true"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom conaffinity="1" condim="1" contype="1" margin="0.001" solimp=".8 .8 .01" solref=".02 1"/>
    <motor ctrllimited="true" ctrlrange="-.4 .4"/>
  </default>
  <option integrator="RK4" timestep="0.002"/>
  <worldbody>
    <geom conaffinity="1" condim="3" name="floor" pos="0 0 0" size="20 20 .125" type="plane"/>
    <body name="torso" pos="0 0 {z0}">
{roots}
      <geom friction="0.9" name="torso_geom" size="0.05 {th}" type="capsule"/>
      <site name="kp_torso_top" pos="0 0 {pth}"/>
      <site name="kp_hip" pos="0 0 -{pth}"/>
{leg}    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="200.0" joint="thigh_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="200.0" joint="leg_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="200.0" joint="foot_joint"/>
  </actuator>
</mujoco>
"#
    );
    let ratio = ch.z0 / 1.25;
    Mjcf {
        xml,
        derived: Derived::Hopper { z_min: 0.7 * ratio },
    }
}

/// Walker2d: `thigh_length` and `shank_length` factors, applied to both legs.
pub(crate) fn walker2d(thigh_length: f64, shank_length: f64) -> Mjcf {
    let ch = Chain::new(1.0, thigh_length, shank_length);
    let (z0, th) = (num(ch.z0), num(ch.torso_half));
    let roots = ch.root_joints();
    let right = ch.leg(
        "",
        "0.050000000000000003",
        "0.040000000000000001",
        &WALKER_FOOT,
    );
    let left = ch.leg(
        "_left",
        "0.050000000000000003",
        "0.040000000000000001",
        &WALKER_FOOT,
    );
    let xml = format!(
        r#"<mujoco model="walker2d">
  <compiler angle="degree" inertiafromgeom="true"/>
  <default>
    <joint armature="0.01" damping=".1" limited="true"/>
    <geom conaffinity="0" condim="3" contype="1" density="1000" friction=".7 .1 .1"/>
  </default>
  <option integrator="RK4" timestep="0.002"/>
  <worldbody>
    <geom conaffinity="1" condim="3" name="floor" pos="0 0 0" size="40 40 40" type="plane"/>
    <body name="torso" pos="0 0 {z0}">
{roots}
      <geom friction="0.9" name="torso_geom" size="0.050000000000000003 {th}" type="capsule"/>
      <site name="kp_torso_top" pos="0 0 {th}"/>
      <site name="kp_hip" pos="0 0 -{th}"/>
{right}{left}    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="thigh_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="leg_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="foot_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="thigh_left_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="leg_left_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="foot_left_joint"/>
  </actuator>
</mujoco>
"#
    );
    let ratio = ch.z0 / 1.25;
    Mjcf {
        xml,
        derived: Derived::Walker2d {
            z_min: 0.8 * ratio,
            z_max: 2.0 * ratio,
        },
    }
}
