//! Feature point tracking (thesis ch. 3): the 26 mouth points followed from
//! the first frame of a video model through the next frames.
//!
//! [`ncc`], [`integral`] and [`ncc_int`] match by the correlation
//! coefficient γ (§3.3);
//! [`windows`] are the content and search windows (§3.3.1–3.3.4);
//! [`mouth_state`] the mouth states (§3.2, Alg. 3.1); [`edges`] the
//! green-channel edge image (§3.5, Alg. 3.3), also used by chapter 4;
//! [`closed_mouth`] the closed-mouth detection and correction (§3.4–3.5,
//! Alg. 3.2, Alg. 3.4); [`tracker`] puts them together in the order of Fig. 3.3.

pub mod closed_mouth;
pub mod edges;
pub mod integral;
pub mod mouth_state;
pub mod ncc;
pub mod ncc_int;
pub mod tracker;
pub mod windows;
