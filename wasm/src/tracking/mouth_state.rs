//! Mouth states from mouth-size changes (thesis §3.2, Alg. 3.1).
//!
//! MW0 = 8.3.x − 8.4.x and MH0 = 8.2.y − 8.9.y of each frame are compared with
//! those of the previous frame: wDiff = MW0 − MW0′, hDiff = MH0 − MH0′. A frame
//! whose size changed is a *changed frame*; pre_wDiff / pre_hDiff are the
//! differences of the last changed frame. Step 2 of Alg. 3.1, in order (a
//! later rule overrides an earlier one, as the text reads):
//!
//! 1. wDiff = 0 and hDiff = 0 → unchanged (the state is kept);
//! 2. wDiff > 0 and hDiff > 0 → opening;
//! 3. hDiff > 0 and pre_hDiff > 0 → opening;
//! 4. wDiff < 0 and pre_wDiff < 0 → closing;
//! 5. hDiff < 0 and pre_hDiff < 0 → closing.
//!
//! The initial state is opening (§3.3.2: the neutral face is a closed mouth
//! that is going to open).
//!
//! Choices where the text is silent or was written for integers:
//! - **Dead band.** The thesis's positions were integers, so "= 0" was exact.
//!   Ours are float pixels: a difference with |d| < `dead_band` (default
//!   0.5 px, the rounding of the thesis's integers) counts as 0.
//! - **MW0′ / MH0′** are the sizes of the last *changed* frame rather than of
//!   the immediately previous frame, so that a slow change of less than the
//!   dead band per frame still accumulates and is seen (with integer
//!   positions, rounding made such a change show up every few frames, too).
//! - **When no rule fires** (e.g. wDiff < 0 but hDiff > 0 after a closing
//!   frame) the state is kept, like "unchanged"; the text's per-frame "none"
//!   is not a state the rest of the chapter uses.
//! - **Step 3** ("update pre_wDiff and pre_hDiff if both … are not equal to
//!   0") is read as "on a changed frame" (not both zero), matching §3.2.2's
//!   "those of the last changed frame".
//!
//! Consequence: at a turn (closed → opening with a constant width), the first
//! opening frame has hDiff > 0 but pre_hDiff < 0 and wDiff = 0, so no rule
//! fires and the previous state is kept for one changed frame.

/// The two states of §3.2.1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MouthState {
    /// The mouth is opening (the initial state, §3.3.2).
    Opening,
    /// The mouth is closing.
    Closing,
}

/// Default dead band in pixels (see the module docs).
pub const DEFAULT_DEAD_BAND: f32 = 0.5;

/// What [`StateDetector::update`] found for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateUpdate {
    /// The state after this frame.
    pub state: MouthState,
    /// True for a changed frame (wDiff or hDiff outside the dead band).
    pub changed: bool,
    /// wDiff and hDiff after the dead band (0 inside it).
    pub w_diff: f32,
    /// hDiff after the dead band (0 inside it).
    pub h_diff: f32,
}

/// Alg. 3.1 over a sequence of frames.
#[derive(Clone, Debug)]
pub struct StateDetector {
    dead_band: f32,
    state: MouthState,
    ref_mw0: f32,
    ref_mh0: f32,
    pre_w: f32,
    pre_h: f32,
}

impl StateDetector {
    /// Starts from the first frame's size, in the opening state. A
    /// non-finite or negative `dead_band` is taken as 0.
    pub fn new(mw0: f32, mh0: f32, dead_band: f32) -> Self {
        let db = if dead_band.is_finite() { dead_band.max(0.0) } else { 0.0 };
        StateDetector {
            dead_band: db,
            state: MouthState::Opening,
            ref_mw0: if mw0.is_finite() { mw0 } else { 0.0 },
            ref_mh0: if mh0.is_finite() { mh0 } else { 0.0 },
            pre_w: 0.0,
            pre_h: 0.0,
        }
    }

    /// The current state.
    pub fn state(&self) -> MouthState {
        self.state
    }

    /// (pre_wDiff, pre_hDiff): the differences of the last changed frame.
    pub fn previous_diffs(&self) -> (f32, f32) {
        (self.pre_w, self.pre_h)
    }

    fn band(&self, d: f32) -> f32 {
        if !d.is_finite() || d.abs() < self.dead_band {
            0.0
        } else {
            d
        }
    }

    /// Steps 1.3–3 of Alg. 3.1 for a frame of size (`mw0`, `mh0`).
    pub fn update(&mut self, mw0: f32, mh0: f32) -> StateUpdate {
        let w = self.band(mw0 - self.ref_mw0);
        let h = self.band(mh0 - self.ref_mh0);
        let (pw, ph) = (self.pre_w, self.pre_h);
        let changed = !(w == 0.0 && h == 0.0);
        let mut s = self.state;
        if changed {
            if w > 0.0 && h > 0.0 {
                s = MouthState::Opening;
            }
            if h > 0.0 && ph > 0.0 {
                s = MouthState::Opening;
            }
            if w < 0.0 && pw < 0.0 {
                s = MouthState::Closing;
            }
            if h < 0.0 && ph < 0.0 {
                s = MouthState::Closing;
            }
            self.pre_w = w;
            self.pre_h = h;
            if mw0.is_finite() {
                self.ref_mw0 = mw0;
            }
            if mh0.is_finite() {
                self.ref_mh0 = mh0;
            }
        }
        self.state = s;
        StateUpdate { state: s, changed, w_diff: w, h_diff: h }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use MouthState::*;

    #[test]
    fn opening_then_closing_with_one_frame_lag_at_turns() {
        let mut d = StateDetector::new(80.0, 30.0, 0.5);
        assert_eq!(d.state(), Opening);
        // Unchanged frames keep the state.
        assert_eq!(d.update(80.2, 30.3).state, Opening);
        assert!(!d.update(80.0, 30.0).changed);
        // Opening: hDiff > 0 with pre_hDiff = 0 and wDiff = 0 → no rule, kept (Opening).
        let u = d.update(80.0, 33.0);
        assert!(u.changed && u.state == Opening);
        assert_eq!(d.update(80.0, 36.0).state, Opening);
        // First closing frame: hDiff < 0, pre_hDiff > 0 → no rule: still Opening.
        assert_eq!(d.update(80.0, 34.0).state, Opening);
        // Second: both negative → Closing.
        assert_eq!(d.update(80.0, 32.0).state, Closing);
        // A pause keeps Closing.
        assert_eq!(d.update(80.1, 32.1).state, Closing);
        // Turn to opening: first frame lags, second switches.
        assert_eq!(d.update(80.0, 34.0).state, Closing);
        assert_eq!(d.update(80.0, 36.0).state, Opening);
        // Width and height both growing switch at once (rule 2).
        let mut d = StateDetector::new(80.0, 30.0, 0.5);
        d.update(80.0, 28.0);
        d.update(80.0, 26.0);
        assert_eq!(d.state(), Closing);
        assert_eq!(d.update(81.0, 27.0).state, Opening);
        // Narrowing twice closes even while the height grows (rule 4 after 3).
        d.update(80.0, 28.0);
        assert_eq!(d.update(79.0, 29.0).state, Closing);
    }

    #[test]
    fn slow_changes_accumulate_and_nan_is_harmless() {
        let mut d = StateDetector::new(80.0, 30.0, 0.5);
        let mut changed = 0;
        for i in 1..=10 {
            if d.update(80.0, 30.0 - 0.2 * i as f32).changed {
                changed += 1;
            }
        }
        assert!(changed >= 3, "{changed}");
        assert_eq!(d.state(), Closing);
        let u = d.update(f32::NAN, f32::NAN);
        assert!(!u.changed);
        assert_eq!(u.state, Closing);
    }
}
