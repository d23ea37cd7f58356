//! Per-point content and search windows and their editing by mouth state
//! (thesis §3.3, §3.3.1–3.3.4).
//!
//! Each point has the thesis's *distance values*: [S_start, S_end, T_start,
//! T_end] from P to the borders of its content window and [X_start, X_end,
//! Y_start, Y_end] from P to the borders of its search window. The content
//! window moves inside the search window, so the offsets tried are
//! dx ∈ [−(X_start − S_start), X_end − S_end] and likewise for dy: with the
//! initial 35×35 content in a 41×41 search window, ±3 px.
//!
//! Choices where the text is silent or garbled:
//! - **Resolution.** The thesis's videos were 640×480 with a mouth about 80 px
//!   wide. Windows describe mouth features, so we scale them by the mouth, not
//!   by the frame: `scale = MW0 / 80` of the first frame
//!   ([`crate::points::pixel_scale`]); the content half-size is
//!   round(17·scale) and the search margin round(3·scale) (at least 1).
//!   addX and addY are measured on the video itself and are not scaled.
//! - **Editing keeps the search margin.** When §3.3.1–3.3.3 change a content
//!   distance, the matching search distance changes with it, so the window
//!   still moves by the margin each way (otherwise a content window with
//!   T_start = addY > the search distance could not move at all). Only the
//!   balancing of §3.3.4 changes the search window itself, to X_start = S_start
//!   and X_end = S_end ("the width of the search window is equal to the width
//!   of the content window").
//! - **§3.3.2 items (2)–(5)** read "S_start of 2.9 = 1; S_end of 2.9 =
//!   Window_content …; S_start of 2.8 = Window_content − 1; S_end of 2.8 = 1":
//!   we take S_end of 2.9 = Window_content − 1 too, by symmetry with 2.8, so
//!   both windows extend towards the mouth's centre with P near their edge.
//! - **§3.3.3 (closing)** lists no values. It says the windows are "opposite"
//!   to opening: the inner upper windows lose height and the inner lower ones
//!   go back to their initial place. We set T_start of 2.7, 2.2 and 2.6 to
//!   addX (half of the opening's addY; T_end stays 0) and give 2.9 and 2.8
//!   their initial square windows again.

use crate::mouth_state::MouthState;
use crate::ncc::{Content, Offsets};
use crate::points::{pixel_scale, MouthPoints, N_POINTS, P};

/// The thesis's initial content window (35×35) and search window (41×41), §3.3.1.
pub const THESIS_CONTENT: i32 = 35;
/// The thesis's search window (41×41), §3.3.1.
pub const THESIS_SEARCH: i32 = 41;

/// Search distances [X_start, X_end, Y_start, Y_end] from P (§3.3, Fig. 3.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Search {
    /// X_start: how far left of P the window's centre may move.
    pub x_start: i32,
    /// X_end: how far right.
    pub x_end: i32,
    /// Y_start: how far up.
    pub y_start: i32,
    /// Y_end: how far down.
    pub y_end: i32,
}

/// The windows of one point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PointWindow {
    /// The content window cut around the point.
    pub content: Content,
    /// The search window around it.
    pub search: Search,
}

impl PointWindow {
    /// A content window with `margin` pixels of search on each side.
    pub fn with_margin(content: Content, margin: i32) -> Self {
        let mut w = PointWindow { content, search: Search { x_start: 0, x_end: 0, y_start: 0, y_end: 0 } };
        w.set_margins(margin, margin, margin, margin);
        w
    }

    fn set_margins(&mut self, left: i32, right: i32, up: i32, down: i32) {
        let c = self.content;
        self.search = Search {
            x_start: c.s_start + left,
            x_end: c.s_end + right,
            y_start: c.t_start + up,
            y_end: c.t_end + down,
        };
    }

    /// Search margins (left, right, up, down): how far the content window can move.
    pub fn margins(&self) -> (i32, i32, i32, i32) {
        let (c, s) = (self.content, self.search);
        (s.x_start - c.s_start, s.x_end - c.s_end, s.y_start - c.t_start, s.y_end - c.t_end)
    }

    /// Changes the content window and keeps the search margins.
    pub fn set_content(&mut self, c: Content) {
        let (l, r, u, d) = self.margins();
        self.content = c;
        self.set_margins(l.max(0), r.max(0), u.max(0), d.max(0));
    }

    /// The offsets the content window is tried at.
    pub fn offsets(&self) -> Offsets {
        let (l, r, u, d) = self.margins();
        Offsets { dx_min: -l.max(0), dx_max: r.max(0), dy_min: -u.max(0), dy_max: d.max(0) }
    }

    /// §3.3.4: X_start = S_start and X_end = S_end, vertical moves only.
    pub fn balanced(mut self) -> Self {
        let (_, _, u, d) = self.margins();
        self.set_margins(0, 0, u, d);
        self
    }
}

/// The windows of all 26 points for the current mouth state.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowSet {
    /// One window per point, in index order.
    pub windows: [PointWindow; N_POINTS],
    /// Content half-size (thesis: 17) and search margin (thesis: 3) at this video's scale.
    pub half: i32,
    /// Search margin in pixels (thesis: 3).
    pub margin: i32,
    /// addX = 2.2.y − 8.1.y and addY = 2·addX of the first frame (§3.3.1 (5)–(6)), ≥ 1.
    pub add_x: i32,
    /// addY = 2·addX.
    pub add_y: i32,
    /// The mouth state the windows are edited for.
    pub state: MouthState,
}

/// (half, margin) of the windows for a mouth of these first-frame points.
pub fn scaled_sizes(first: &MouthPoints) -> (i32, i32) {
    let s = pixel_scale(first);
    let half = ((((THESIS_CONTENT - 1) / 2) as f32 * s).round() as i32).max(2);
    let margin = ((((THESIS_SEARCH - THESIS_CONTENT) / 2) as f32 * s).round() as i32).max(1);
    (half, margin)
}

impl WindowSet {
    /// §3.3.1 for these first-frame points, then the opening state's editing
    /// (§3.3.2: the initial state is opening).
    pub fn initial(first: &MouthPoints) -> Self {
        let (half, margin) = scaled_sizes(first);
        Self::with_sizes(first, half, margin)
    }

    /// As [`WindowSet::initial`] with an explicit content half-size and margin.
    pub fn with_sizes(first: &MouthPoints, half: i32, margin: i32) -> Self {
        let half = half.max(1);
        let margin = margin.max(0);
        let ulh = first.upper_lip_height();
        let add_x = if ulh.is_finite() { (ulh.abs().round() as i32).clamp(1, 4 * half) } else { 1 };
        let add_y = 2 * add_x;
        let w = PointWindow::with_margin(Content::square(half), margin);
        let mut set = WindowSet { windows: [w; N_POINTS], half, margin, add_x, add_y, state: MouthState::Opening };
        // §3.3.1 initial values of the inner-mouth points.
        set.edit(P::P2_2, |c| c.t_start = add_y);
        for p in [P::P2_7, P::P2_2, P::P2_6] {
            set.edit(p, |c| c.t_end = 0);
        }
        set.apply_state(MouthState::Opening);
        set
    }

    fn edit(&mut self, p: P, f: impl FnOnce(&mut Content)) {
        let w = &mut self.windows[p.index()];
        let mut c = w.content;
        f(&mut c);
        w.set_content(c);
    }

    /// The windows of point `p`.
    pub fn get(&self, p: P) -> PointWindow {
        self.windows[p.index()]
    }

    /// Window editing for a state (§3.3.2 opening, §3.3.3 closing; see the
    /// module docs for the closing values).
    pub fn apply_state(&mut self, state: MouthState) {
        self.state = state;
        let (half, add_x, add_y) = (self.half, self.add_x, self.add_y);
        let wc = 2 * half + 1;
        match state {
            MouthState::Opening => {
                for p in [P::P2_7, P::P2_6, P::P2_2] {
                    self.edit(p, |c| {
                        c.t_start = add_y;
                        c.t_end = 0;
                    });
                }
                self.edit(P::P2_9, |c| {
                    c.s_start = 1;
                    c.s_end = wc - 1;
                });
                self.edit(P::P2_8, |c| {
                    c.s_start = wc - 1;
                    c.s_end = 1;
                });
            }
            MouthState::Closing => {
                for p in [P::P2_7, P::P2_6, P::P2_2] {
                    self.edit(p, |c| {
                        c.t_start = add_x;
                        c.t_end = 0;
                    });
                }
                for p in [P::P2_9, P::P2_8] {
                    self.edit(p, |c| *c = Content::square(half));
                }
            }
        }
    }
}

/// Robust mode's content windows (a departure from §3.3, see
/// [`crate::tracker::TrackMode::Robust`]): each point's window holds only
/// what moves with that point, extending the thesis's own idea for 2.2
/// (T_end = 0, §3.3.1) to every lip point:
/// - outer upper lip (8.6, 8.9, 8.1, 8.10, 8.5): skin above and the upper lip
///   down to its inner contour (T_end = upper lip height, addX);
/// - inner upper lip (2.7, 2.2, 2.6): the upper lip above (T_start = addY, T_end = 0);
/// - inner lower lip (2.9, 2.3, 2.8): the lower lip below (T_start = 0,
///   T_end = lower lip height + addX);
/// - outer lower lip: the lower lip above and the skin below (T_start =
///   lower lip height);
/// - corners, chin, cheeks, nose: the square window.
///
/// The cavity and the teeth, which appear and vanish as the mouth moves,
/// are thus kept out of every template but the corners'.
pub fn robust_windows(first: &MouthPoints, half: i32, margin: i32) -> [PointWindow; N_POINTS] {
    use P::*;
    let clampi = |v: f32| if v.is_finite() { (v.abs().round() as i32).clamp(1, 2 * half) } else { half };
    let upper = clampi(first.upper_lip_height());
    let lower = clampi(first[P8_2].y - first[P2_3].y);
    let sq = Content::square(half);
    let mut out = [PointWindow::with_margin(sq, margin); N_POINTS];
    for p in crate::points::ALL {
        let c = match p {
            P8_6 | P8_9 | P8_1 | P8_10 | P8_5 => Content { t_end: upper, ..sq },
            P2_7 | P2_2 | P2_6 => Content { t_start: (2 * upper).max(half / 2), t_end: 0, ..sq },
            P2_9 | P2_3 | P2_8 => Content { t_start: 0, t_end: lower + upper, ..sq },
            P84_88 | P8_8 | P88_82 | P8_2 | P82_87 | P8_7 | P87_83 => Content { t_start: lower, ..sq },
            _ => sq,
        };
        out[p.index()] = PointWindow::with_margin(c, margin);
    }
    out
}

/// The points §3.3.4 balances, in the order it lists them.
pub const BALANCED: [P; 15] = [
    P::P2_2,
    P::P2_3,
    P::P8_2,
    P::P2_7,
    P::P2_9,
    P::P8_8,
    P::P2_6,
    P::P2_8,
    P::P8_7,
    P::P8_6,
    P::P8_5,
    P::P84_88,
    P::P88_82,
    P::P82_87,
    P::P87_83,
];

/// §3.3.4: the x at which point `p` is searched (vertically only), from the
/// current frame's 8.4, 8.9, 8.1, 8.10, 8.3 (and 8.2 for the P-points), or
/// `None` when `p` is not balanced.
pub fn balanced_x(m: &MouthPoints, p: P) -> Option<f32> {
    let x = |q: P| m[q].x;
    let avg = |a: f32, b: f32| (a + b) * 0.5;
    Some(match p {
        P::P2_2 | P::P2_3 | P::P8_2 => x(P::P8_1),
        P::P2_7 | P::P2_9 | P::P8_8 => avg(x(P::P8_4), x(P::P8_1)),
        P::P2_6 | P::P2_8 | P::P8_7 => avg(x(P::P8_1), x(P::P8_3)),
        P::P8_6 => avg(x(P::P8_4), x(P::P8_9)),
        P::P8_5 => avg(x(P::P8_10), x(P::P8_3)),
        P::P84_88 => x(P::P8_4) + 0.25 * (x(P::P8_2) - x(P::P8_4)),
        P::P88_82 => x(P::P8_4) + 0.75 * (x(P::P8_2) - x(P::P8_4)),
        P::P82_87 => x(P::P8_2) + 0.25 * (x(P::P8_3) - x(P::P8_2)),
        P::P87_83 => x(P::P8_2) + 0.75 * (x(P::P8_3) - x(P::P8_2)),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::fit_to_box;

    #[test]
    fn thesis_sizes_at_thesis_scale() {
        // An 80 px mouth is the thesis's scale: 35 in 41, ±3 px.
        let m = fit_to_box(100.0, 200.0, 180.0, 232.0).unwrap();
        let set = WindowSet::initial(&m);
        assert_eq!((set.half, set.margin), (17, 3));
        let w = set.get(P::P8_4);
        assert_eq!(w.content, Content::square(17));
        assert_eq!(w.search, Search { x_start: 20, x_end: 20, y_start: 20, y_end: 20 });
        assert_eq!(w.offsets(), Offsets::square(3));
        // Inner upper points: content above P only, still ±3 px of search.
        let c = set.get(P::P2_2).content;
        assert_eq!((c.t_start, c.t_end), (set.add_y, 0));
        assert_eq!(set.get(P::P2_2).offsets(), Offsets::square(3));
        assert_eq!(set.add_y, 2 * set.add_x);
        // Opening: 2.9 extends right, 2.8 left.
        let c9 = set.get(P::P2_9).content;
        let c8 = set.get(P::P2_8).content;
        assert_eq!((c9.s_start, c9.s_end), (1, 34));
        assert_eq!((c8.s_start, c8.s_end), (34, 1));
        // A twice larger mouth doubles the windows.
        let big = fit_to_box(100.0, 200.0, 260.0, 264.0).unwrap();
        assert_eq!(scaled_sizes(&big), (34, 6));
    }

    #[test]
    fn closing_is_the_opposite_and_balancing_is_vertical() {
        let m = fit_to_box(100.0, 200.0, 180.0, 232.0).unwrap();
        let mut set = WindowSet::initial(&m);
        set.apply_state(MouthState::Closing);
        assert_eq!(set.get(P::P2_7).content.t_start, set.add_x);
        assert_eq!(set.get(P::P2_9).content, Content::square(17));
        set.apply_state(MouthState::Opening);
        assert_eq!(set.get(P::P2_7).content.t_start, set.add_y);
        let b = set.get(P::P8_2).balanced();
        let o = b.offsets();
        assert_eq!((o.dx_min, o.dx_max, o.dy_min, o.dy_max), (0, 0, -3, 3));
        assert_eq!(b.search.x_start, b.content.s_start);
        assert_eq!(balanced_x(&m, P::P2_3), Some(m[P::P8_1].x));
        assert_eq!(balanced_x(&m, P::P8_4), None);
        let l = balanced_x(&m, P::P84_88).unwrap();
        assert!((l - (m[P::P8_4].x + 0.25 * (m[P::P8_2].x - m[P::P8_4].x))).abs() < 1e-4);
    }
}
