//! The keypoint observation: positions of every link's end points (shared at joints), relative
//! to the root's horizontal position, followed by their linear velocities; no joint angles.
//!
//! Positions and velocities are planar: (x, z) for the robots that move in the x–z plane and
//! (x, y) for Swimmer, which moves in the horizontal plane. The horizontal reference is the root
//! body's frame origin (the tracked point `qpos[0]`, and `qpos[1]` for Swimmer); heights stay
//! absolute. The cart-poles have no moving root (the rail is fixed), so their positions are
//! relative to the rail's centre. Velocities are world-frame linear velocities of the points.
//! The observation is `[p_1, …, p_K, v_1, …, v_K]`, 4·K numbers.
//!
//! | robot | keypoints (site names without `kp_`) | dim |
//! |---|---|---|
//! | inverted_pendulum | cart, pole_tip | 8 |
//! | inverted_double_pendulum | cart, pole1_tip, pole2_tip | 12 |
//! | hopper | torso_top, hip, knee, ankle, heel, toe | 24 |
//! | walker2d | torso_top, hip, knee, ankle, toe, knee_left, ankle_left, toe_left | 32 |
//! | swimmer | head_tip, neck, waist, tail_tip | 16 |
//! | half_cheetah | torso_back, torso_front, head_tip, bknee, bankle, btoe, fknee, fankle, ftoe | 36 |
//!
//! The hips are shared by torso and thigh (Walker's two thighs share one hip); Walker's heel
//! is its ankle (its foot has no heel), and HalfCheetah's thighs hang at the torso's ends.
use crate::Family;

/// Keypoint names of a family, in observation order (each is a site `kp_<name>` in the model).
pub fn names(family: Family) -> &'static [&'static str] {
    match family {
        Family::InvertedPendulum => &["cart", "pole_tip"],
        Family::InvertedDoublePendulum => &["cart", "pole1_tip", "pole2_tip"],
        Family::Hopper => &["torso_top", "hip", "knee", "ankle", "heel", "toe"],
        Family::Walker2d => &[
            "torso_top",
            "hip",
            "knee",
            "ankle",
            "toe",
            "knee_left",
            "ankle_left",
            "toe_left",
        ],
        Family::Swimmer => &["head_tip", "neck", "waist", "tail_tip"],
        Family::HalfCheetah => &[
            "torso_back",
            "torso_front",
            "head_tip",
            "bknee",
            "bankle",
            "btoe",
            "fknee",
            "fankle",
            "ftoe",
        ],
    }
}

/// The two world axes a family moves in (indices into x, y, z).
pub fn plane_axes(family: Family) -> [usize; 2] {
    match family {
        Family::Swimmer => [0, 1],
        _ => [0, 2],
    }
}

/// Which of the plane's two axes are horizontal and so taken relative to the root.
pub fn relative_axes(family: Family) -> [bool; 2] {
    match family {
        Family::InvertedPendulum | Family::InvertedDoublePendulum => [false, false],
        Family::Swimmer => [true, true],
        _ => [true, false],
    }
}

/// Dimension of the keypoint observation.
pub fn obs_dim(family: Family) -> usize {
    4 * names(family).len()
}
