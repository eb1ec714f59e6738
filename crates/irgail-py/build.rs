//! The installed extension (`site-packages/irgail/_native*.so`) finds MuJoCo in the `mujoco`
//! wheel beside it (`site-packages/mujoco/libmujoco.so.3.17.0`), the library it was built against.
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,-rpath,$ORIGIN/../mujoco");
}
