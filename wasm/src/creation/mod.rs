//! Virtual face creation (thesis ch. 4): the photo's mouth re-shaped after
//! each tracked frame of the video model.
//!
//! [`bilinear`] holds the bilinear maps of a quad (§4.3.1–4.3.2); [`warp`]
//! quad-to-quad warping and the samplers (§4.3); [`quads`] the 27 mouth quads
//! and the scaling division (§4.1.1, §4.4.2); [`scaling`] the mouth's
//! relative scaling (§4.4.2, Alg. 4.2); [`mouth_region`] the mouth region's
//! extraction, smoothing and feathering (§4.4.3–4.4.4, Alg. 4.3–4.4);
//! [`compose`] one talking frame (§4.4, Fig. 4.14).

pub mod bilinear;
pub mod compose;
pub mod mouth_region;
pub mod quads;
pub mod scaling;
pub mod warp;
