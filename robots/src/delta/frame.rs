//! What `supervisor render` and `supervisor bench camera` need of the Delta
//! ([`crate::frame`]): where its start is.

use super::robot::Delta;
use super::schema::DeltaScenario;
use crate::frame::Frames;
use crate::run::MAX_COORDS;

impl Frames for Delta {
    const LEG: &'static str = "forearm";
    const PLACED: &'static str = "platform";

    fn start_at(s: &DeltaScenario, pose: &[f64; MAX_COORDS]) -> DeltaScenario {
        let mut s = s.clone();
        s.plant.start_m = [pose[0], pose[1], pose[2]];
        s
    }
}
