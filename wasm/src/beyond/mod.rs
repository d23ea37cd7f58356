//! Beyond the thesis: what it names as limits or future work, built on the
//! tracker of chapter 3.
//!
//! The thesis assumes a head that faces the camera and does not move quickly
//! (§1.3.2 (2)–(3)) and names automatic detection of the feature points and
//! better tracking as future work (§6.2 (1), (4)). [`head_motion`] estimates
//! the head's similarity from rigid skin (the Stabilized mode of
//! [`crate::tracker`]); [`landmark_head`] from a face detector's rigid
//! landmarks; [`similarity`] is the transform both fit; [`guide`] pulls the
//! NCC tracker towards a face detector's points and re-acquires it when it
//! has drifted; [`confidence`] says how much to trust each tracked frame;
//! [`hold`] what to compose where it is low or no face was found.

pub mod confidence;
pub mod guide;
pub mod head_motion;
pub mod hold;
pub mod landmark_head;
pub mod similarity;
