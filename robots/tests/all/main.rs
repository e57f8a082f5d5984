//! The robots crate's integration tests, one test binary: the cameras of
//! every robot's scene, the Delta's scenario and model, the registry.

mod cameras;
mod delta;
mod registry;
