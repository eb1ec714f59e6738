//! HalfCheetah (Gymnasium's `half_cheetah.xml`, angles in radians).
//!
//! `torso_length` scales the torso capsule; the thighs stay at its ends and the head at its front.
//! `back_leg_length` scales all three back-leg links: each link's geom position and half-length,
//! and the position of its child body (which hangs off that link); the capsules' angles stay.
//! `back_leg_gear` scales the back-leg gears (120, 90, 60). Joint stiffness and damping are not
//! scaled. Masses follow the geometry at the density that gives 14 kg at default (see
//! [`super::Derived::HalfCheetah`]). The torso starts where the lowest point of the robot keeps
//! the default's clearance above the floor: z0 = 0.7 + (clearance at default − lowest point at
//! z0 = 0.7), found by forward kinematics of a probe model at qpos0.
use super::{num, Derived, Mjcf};
use crate::RobotError;
use mujoco_rs::prelude::{MjData, MjModel};
use std::sync::OnceLock;

fn xml(torso: f64, leg: f64, gear: f64, z0: f64) -> String {
    let ht = 0.5 * torso;
    let (mht, pht, head_x) = (num(-ht), num(ht), num(0.6 + 0.5 * (torso - 1.0)));
    let s = |x: f64| num(x * leg);
    let (bt_gx, bt_gz, bt_h) = (s(0.1), s(-0.13), s(0.145));
    let (bs_x, bs_z, bs_gx, bs_gz, bs_h) = (s(0.16), s(-0.25), s(-0.14), s(-0.07), s(0.15));
    let (bf_x, bf_z, bf_gx, bf_gz, bf_h) = (s(-0.28), s(-0.14), s(0.03), s(-0.097), s(0.094));
    // Keypoints at the distal ends of the foot and head capsules: centre ∓ half · (sin θ, 0, cos θ).
    let end = |cx: f64, cz: f64, theta: f64, half: f64, sign: f64| {
        (
            num(cx + sign * half * theta.sin()),
            num(cz + sign * half * theta.cos()),
        )
    };
    let (htx, htz) = end(0.6 + 0.5 * (torso - 1.0), 0.1, 0.87, 0.15, 1.0);
    let (btx, btz) = end(0.03 * leg, -0.097 * leg, -0.27, 0.094 * leg, -1.0);
    let (ftx, ftz) = end(0.045, -0.07, -0.6, 0.07, -1.0);
    let (g1, g2, g3) = (num(120.0 * gear), num(90.0 * gear), num(60.0 * gear));
    let z0 = num(z0);
    format!(
        r#"<mujoco model="half_cheetah">
  <compiler angle="radian" inertiafromgeom="true"/>
  <default>
    <joint armature=".1" damping=".01" limited="true" solimplimit="0 .8 .03" solreflimit=".02 1" stiffness="8"/>
    <geom conaffinity="0" condim="3" contype="1" friction=".4 .1 .1" solimp="0.0 0.8 0.01" solref="0.02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <option gravity="0 0 -9.81" timestep="0.01"/>
  <worldbody>
    <geom conaffinity="1" condim="3" name="floor" pos="0 0 0" size="40 40 40" type="plane"/>
    <body name="torso" pos="0 0 {z0}">
      <joint armature="0" axis="1 0 0" damping="0" limited="false" name="rootx" pos="0 0 0" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 0 1" damping="0" limited="false" name="rootz" pos="0 0 0" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 1 0" damping="0" limited="false" name="rooty" pos="0 0 0" stiffness="0" type="hinge"/>
      <geom fromto="{mht} 0 0 {pht} 0 0" name="torso" size="0.046" type="capsule"/>
      <geom axisangle="0 1 0 .87" name="head" pos="{head_x} 0 .1" size="0.046 .15" type="capsule"/>
      <site name="kp_torso_back" pos="{mht} 0 0"/>
      <site name="kp_torso_front" pos="{pht} 0 0"/>
      <site name="kp_head_tip" pos="{htx} 0 {htz}"/>
      <body name="bthigh" pos="{mht} 0 0">
        <joint axis="0 1 0" damping="6" name="bthigh" pos="0 0 0" range="-.52 1.05" stiffness="240" type="hinge"/>
        <geom axisangle="0 1 0 -3.8" name="bthigh" pos="{bt_gx} 0 {bt_gz}" size="0.046 {bt_h}" type="capsule"/>
        <body name="bshin" pos="{bs_x} 0 {bs_z}">
          <joint axis="0 1 0" damping="4.5" name="bshin" pos="0 0 0" range="-.785 .785" stiffness="180" type="hinge"/>
          <geom axisangle="0 1 0 -2.03" name="bshin" pos="{bs_gx} 0 {bs_gz}" size="0.046 {bs_h}" type="capsule"/>
          <site name="kp_bknee" pos="0 0 0"/>
          <body name="bfoot" pos="{bf_x} 0 {bf_z}">
            <joint axis="0 1 0" damping="3" name="bfoot" pos="0 0 0" range="-.4 .785" stiffness="120" type="hinge"/>
            <geom axisangle="0 1 0 -.27" name="bfoot" pos="{bf_gx} 0 {bf_gz}" size="0.046 {bf_h}" type="capsule"/>
            <site name="kp_bankle" pos="0 0 0"/>
            <site name="kp_btoe" pos="{btx} 0 {btz}"/>
          </body>
        </body>
      </body>
      <body name="fthigh" pos="{pht} 0 0">
        <joint axis="0 1 0" damping="4.5" name="fthigh" pos="0 0 0" range="-1 .7" stiffness="180" type="hinge"/>
        <geom axisangle="0 1 0 .52" name="fthigh" pos="-.07 0 -.12" size="0.046 .133" type="capsule"/>
        <body name="fshin" pos="-.14 0 -.24">
          <joint axis="0 1 0" damping="3" name="fshin" pos="0 0 0" range="-1.2 .87" stiffness="120" type="hinge"/>
          <geom axisangle="0 1 0 -.6" name="fshin" pos=".065 0 -.09" size="0.046 .106" type="capsule"/>
          <site name="kp_fknee" pos="0 0 0"/>
          <body name="ffoot" pos=".13 0 -.18">
            <joint axis="0 1 0" damping="1.5" name="ffoot" pos="0 0 0" range="-.5 .5" stiffness="60" type="hinge"/>
            <geom axisangle="0 1 0 -.6" name="ffoot" pos=".045 0 -.07" size="0.046 .07" type="capsule"/>
            <site name="kp_fankle" pos="0 0 0"/>
            <site name="kp_ftoe" pos="{ftx} 0 {ftz}"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor gear="{g1}" joint="bthigh" name="bthigh"/>
    <motor gear="{g2}" joint="bshin" name="bshin"/>
    <motor gear="{g3}" joint="bfoot" name="bfoot"/>
    <motor gear="120" joint="fthigh" name="fthigh"/>
    <motor gear="60" joint="fshin" name="fshin"/>
    <motor gear="30" joint="ffoot" name="ffoot"/>
  </actuator>
</mujoco>
"#
    )
}

fn compile(xml: &str) -> Result<MjModel, RobotError> {
    MjModel::from_xml_string(xml).map_err(|e| RobotError::Compile {
        family: "half_cheetah",
        message: format!("{e:?}"),
    })
}

/// Lowest point of any robot geom (capsules) at qpos0, with the torso at `z0` = 0.7.
fn lowest_point(model: &MjModel) -> f64 {
    let mut data = MjData::new(model);
    data.forward();
    let (sizes, types) = (model.geom_size(), model.geom_type());
    let (pos, mat) = (data.geom_xpos(), data.geom_xmat());
    let mut lowest = f64::INFINITY;
    for g in 0..sizes.len() {
        if types[g] == mujoco_rs::prelude::MjtGeomBase::mjGEOM_CAPSULE {
            // The capsule's axis is the geom frame's z axis (third column of xmat).
            let z = pos[g][2] - mat[g][8].abs() * sizes[g][1] - sizes[g][0];
            lowest = lowest.min(z);
        }
    }
    lowest
}

/// Constants of the default robot: (clearance of its lowest point at z0 = 0.7, its total mass at
/// density 1000).
fn default_constants() -> Result<(f64, f64), RobotError> {
    static CONSTANTS: OnceLock<(f64, f64)> = OnceLock::new();
    if let Some(c) = CONSTANTS.get() {
        return Ok(*c);
    }
    let model = compile(&xml(1.0, 1.0, 1.0, 0.7))?;
    let c = (lowest_point(&model), model.totalmass());
    Ok(*CONSTANTS.get_or_init(|| c))
}

pub(crate) fn half_cheetah(torso: f64, leg: f64, gear: f64) -> Result<Mjcf, RobotError> {
    let (clearance, default_mass) = default_constants()?;
    let probe = compile(&xml(torso, leg, 1.0, 0.7))?;
    let z0 = 0.7 + (clearance - lowest_point(&probe));
    Ok(Mjcf {
        xml: xml(torso, leg, gear, z0),
        derived: Derived::HalfCheetah {
            mass_scale: 14.0 / default_mass,
        },
    })
}
