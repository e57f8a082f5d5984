//! The renderer never writes the process environment: a renderer is made on
//! a worker thread in the parallel experiments, where writing it would race
//! every other thread's reads. Setting Mesa's runtime directory is
//! `set_mesa_runtime_dir`'s job, called at the start of `main`.
//!
//! One test in its own binary (its own process): nothing else reads the
//! environment while it changes it.

use kinematics::Intrinsics;

#[test]
fn creating_a_renderer_leaves_the_environment_alone_and_main_sets_the_runtime_dir() {
    std::env::remove_var("XDG_RUNTIME_DIR");
    let before: Vec<_> = std::env::vars_os().collect();
    // whether or not an adapter is found, the environment stays as it was
    let _ = camera::GpuRenderer::new(Intrinsics::centred(64, 48, 60.0, 60.0), 2);
    let after: Vec<_> = std::env::vars_os().collect();
    assert_eq!(before, after, "creating a renderer changed the environment");

    camera::set_mesa_runtime_dir();
    let dir = std::env::var_os("XDG_RUNTIME_DIR").expect("set_mesa_runtime_dir sets XDG_RUNTIME_DIR");
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(&dir).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o700, "{dir:?} must be private");
    // a variable that is set already is left as it is
    std::env::set_var("XDG_RUNTIME_DIR", "/nonexistent-but-set");
    camera::set_mesa_runtime_dir();
    assert_eq!(std::env::var_os("XDG_RUNTIME_DIR").unwrap(), "/nonexistent-but-set");
}
