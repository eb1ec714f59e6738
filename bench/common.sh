# Sourced by bench/ppo_returns.sh and bench/ppo_auto_speed.sh from the repository root:
# the six families in table order, and a release build with the MuJoCo library in place.
ALL_ROBOTS="inverted_pendulum inverted_double_pendulum swimmer hopper walker2d half_cheetah"
build_irgail() {
  ./scripts/setup_mujoco.sh
  cargo build --release --quiet -p irgail
}
