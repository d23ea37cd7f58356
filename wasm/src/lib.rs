//! talkface engine: makes the mouth of a face in one photo follow a video model,
//! after Huang, "A Study on Automatic Creation of Virtual Faces with Dynamic Mouth
//! Movements from Single Images Using Video Models" (NCTU, 2009).
//!
//! The modules follow the thesis: [`tracking`] is chapter 3 (the feature
//! point tracker), [`creation`] chapter 4 (virtual face creation), [`beyond`]
//! what the thesis leaves as future work (§6.2: head motion, detector
//! guidance). [`points`] is the mouth model of chapter 2. Every module is
//! also re-exported at the crate root (`talkface::ncc` is
//! `talkface::tracking::ncc`).
//!
//! Every algorithm is plain Rust over slices; `wasm_api` is the thin
//! wasm-bindgen layer and is compiled only for `wasm32`.

#![deny(missing_docs)]
// `!(a <= b)` is deliberate throughout: a NaN takes the refusing branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod frame;
pub mod points;
pub mod synth;

pub mod beyond;
pub mod creation;
pub mod tracking;

pub use beyond::{confidence, guide, head_motion, hold, landmark_head};
pub use creation::{bilinear, compose, mouth_region, quads, scaling, warp};
pub use tracking::{closed_mouth, edges, mouth_state, ncc, ncc_int, tracker, windows};

#[cfg(target_arch = "wasm32")]
mod wasm_api;
#[cfg(all(target_arch = "wasm32", feature = "bench"))]
mod wasm_bench;

pub use error::CoreError;
pub use frame::{Plane, RgbaView};
pub use points::{MouthPoints, Pt, P};
