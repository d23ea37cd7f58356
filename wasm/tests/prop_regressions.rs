//! Fixed inputs that once panicked the engine, found by `prop_engine`'s
//! fuzzing (seed in each name), and the checks that now turn bad input into
//! a clear error.

use talkface::compose::{ComposeParams, Compositor};
use talkface::points::{fit_to_box, MouthPoints, Pt, P};
use talkface::tracker::{TrackMode, Tracker, TrackerParams};
use talkface::RgbaView;

/// A frame's size, points and shape points.
type Frame<'a> = ((usize, usize), &'a [f32; 52], &'a [f32; 52]);

fn pts(xy: &[f32; 52]) -> MouthPoints {
    MouthPoints::from_flat(xy).unwrap()
}

fn gray(w: usize, h: usize) -> Vec<u8> {
    (0..w * h).flat_map(|i| [120 + (i * 7 % 60) as u8, 90, 80, 255]).collect()
}

/// Composes `frames` (size, points, shape points) in turn on one canvas;
/// every call must return. The frames composed (`Ok`), as a bit mask.
fn compose_all(photo: (usize, usize), photo_pts: &[f32; 52], first: &[f32; 52], frames: &[Frame]) -> usize {
    let img = gray(photo.0, photo.1);
    let view = RgbaView::new("photo", &img, photo.0, photo.1).unwrap();
    let mut comp = Compositor::new(view, &pts(photo_pts), &pts(first), ComposeParams::default()).unwrap();
    let mut canvas = comp.canvas();
    let mut ok = 0;
    for (k, &((w, h), p, s)) in frames.iter().enumerate() {
        let frame = gray(w, h);
        let view = RgbaView::new("video frame", &frame, w, h).unwrap();
        let r = comp.compose_to(view, &pts(p), &pts(s), &mut canvas);
        ok |= (r.is_ok() as usize) << k;
        assert_eq!(canvas.data().len(), photo.0 * photo.1 * 4);
    }
    ok
}

const S232_PHOTO: [f32; 52] = [
    -627.5961, 11.385242, -390.91034, 11.382509, -147.4621, 11.380421, 48.64901, 11.381224, 244.76013, 11.380421,
    488.20837, 11.382509, 724.8941, 11.385242, -458.53482, 11.389259, -289.47354, 11.39167, -120.41226, 11.392956,
    48.64901, 11.393277, 217.7103, 11.392956, 386.77158, 11.39167, 555.8328, 11.389259, -526.1593, 11.385563,
    -255.66132, 11.385885, 48.64901, 11.386045, 352.95926, 11.385885, 623.4573, 11.385563, -255.66132, 11.386206,
    48.64901, 11.386367, 352.95926, 11.386206, 48.64901, 11.407964, -1168.5922, 11.377804, 1265.8904, 11.377804,
    48.64901, 11.376451,
];
const S232_FIRST: [f32; 52] = [
    -239.85939, 32.352783, -130.33171, -35.752205, -17.674675, -87.8325, 73.07683, -67.80161, 163.82832, -87.8325,
    276.48535, -35.752205, 386.01306, 32.352783, -161.62534, 132.50717, -83.39128, 192.59982, -5.1572266, 224.6492,
    73.07683, 232.66156, 151.31088, 224.6492, 229.54494, 192.59982, 307.779, 132.50717, -192.91896, 40.365135,
    -67.74446, 48.377487, 73.07683, 52.383663, 213.89812, 48.377487, 339.07263, 40.365135, -67.74446, 56.38984,
    73.07683, 60.396015, 213.89812, 56.38984, 73.07683, 558.08563, -490.2083, -139.76215, 636.362, -139.76215,
    73.07683, -171.05576,
];
const S232_PTS: [f32; 52] = [
    76.73935, 22.936623, 103.47423, 14.961858, 130.97296, 8.863507, 153.12471, 11.209027, 175.27646, 8.863507,
    202.77519, 14.961858, 229.51007, 22.936623, 95.83569, 34.66422, 114.93203, 41.700775, 134.02837, 45.453606,
    153.12471, 46.391815, 172.22105, 45.453606, 191.31738, 41.700775, 210.41373, 34.66422, 88.19715, 23.87483,
    118.7513, 24.813038, 153.12471, 25.282143, 187.49812, 24.813038, 218.05228, 23.87483, 118.7513, 25.751245,
    153.12471, 26.220348, 187.49812, 25.751245, 153.12471, 151.26404, 15.631058, -19.075325, 290.61835, -19.075325,
    153.12471, -26.71386,
];

/// The adaptive mesh's last grid column reaches past R1 and the window: its
/// cells' "any pixel inside" test sliced the label image from past its end
/// (`Raster::any_inside`).
#[test]
fn mesh_cell_past_the_window_seed_232() {
    assert_eq!(compose_all((101, 32), &S232_PHOTO, &S232_FIRST, &[((220, 103), &S232_PTS, &S232_PTS)]), 0b1);
}

const S2467_PHOTO: [f32; 52] = [
    12.678377,
    73.45447,
    14.6888485,
    65.23747,
    23.870586,
    84.4396,
    16.765272,
    54.165623,
    18.903004,
    86.28087,
    47.71117,
    47.895973,
    54.795326,
    73.162796,
    27.307127,
    62.367043,
    -8.809515,
    94.28659,
    42.96676,
    51.43582,
    40.17272,
    97.31446,
    1.2037544,
    85.51207,
    -1.0318756,
    50.075348,
    24.666677,
    64.89874,
    5.154009,
    85.80509,
    42.724754,
    33.857574,
    18.4753,
    89.31761,
    31.438778,
    76.35268,
    47.962605,
    39.905888,
    24.31287,
    54.926414,
    -1.0343723,
    74.093216,
    38.01223,
    53.586098,
    6.709301,
    59.194946,
    -0.38737202,
    57.254356,
    58.476997,
    66.74269,
    28.913996,
    44.37188,
];
const S2467_FIRST: [f32; 52] = [
    156.6648, 144.6051, 167.6337, 138.3888, 178.916, 133.63513, 188.00452, 135.46344, 197.09303, 133.63513, 208.37534,
    138.3888, 219.34424, 144.6051, 164.49973, 153.74677, 172.33466, 159.23175, 180.16959, 162.15707, 188.00452,
    162.88843, 195.83945, 162.15707, 203.67438, 159.23175, 211.50931, 153.74677, 161.36575, 145.33646, 173.90164,
    146.06778, 188.00452, 146.43344, 202.10739, 146.06778, 214.64328, 145.33646, 173.90164, 146.7991, 188.00452,
    147.16476, 202.10739, 146.7991, 188.00452, 197.25583, 131.59302, 127.36826, 244.416, 127.36826, 188.00452,
    124.23429,
];
const S2467_PTS0: [f32; 52] = [
    153.85579, 144.09975, 167.3236, 136.74818, 176.76248, 135.63055, 189.33057, 136.15865, 199.79417, 131.90831,
    206.5658, 136.93488, 221.21878, 147.0885, 163.30789, 151.12354, 174.1919, 156.84956, 180.45306, 160.78088,
    189.92693, 160.22353, 196.02264, 164.31656, 203.12103, 160.24707, 210.98071, 154.09633, 160.30414, 142.84653,
    174.93675, 144.6092, 189.91869, 147.49515, 199.94017, 146.24493, 217.00362, 144.29883, 172.166, 146.58105,
    189.15242, 145.90477, 201.09726, 149.26526, 190.7334, 199.11731, 133.13315, 128.97867, 243.59938, 129.22656,
    186.99992, 121.86524,
];
const S2467_SHAPE0: [f32; 52] = [
    142.66612, 93.883446, 151.94334, 85.69066, 159.16739, 83.12221, 169.14725, 81.288124, 176.6166, 76.072266,
    182.84242, 78.81387, 196.18492, 84.177536, 151.35773, 97.71622, 160.94331, 100.27194, 166.57162, 102.24346,
    173.92345, 100.109436, 179.45058, 102.23777, 184.3054, 97.766464, 189.3865, 91.52191, 147.51372, 91.74361,
    159.33838, 90.51107, 171.63884, 90.0995, 179.2974, 87.3225, 192.3702, 82.73776, 157.512, 92.55792, 170.7515,
    88.98575, 180.74808, 89.49101, 181.51903, 130.55672, 123.66049, 85.69904, 210.59125, 66.12265, 164.75584, 70.46289,
];
const S2467_PTS1: [f32; 52] = [
    206.357, -142.52208, -100.95006, 99.03867, 179.05699, 136.43889, 327.10385, -144.49883, -166.90384, 265.52606,
    207.07932, 136.85464, 222.28061, 145.97694, -41.22833, -61.055027, -71.47546, -97.021164, 178.01118, 159.88461,
    189.91228, 159.51022, 64.32017, 219.16254, 203.01146, 162.36519, 209.02716, 155.54802, 159.41743, 140.89316,
    174.0805, 142.18001, -25.77539, 69.84618, 199.33763, 143.87282, 216.17842, 144.49101, 204.93129, 166.1035,
    14.21647, 7.5784154, 201.4907, 148.2347, 192.84203, 199.53915, 134.75285, 128.25627, 242.86308, 126.48784,
    189.75323, 120.311584,
];

/// A mesh quarter wholly past R1 (x0 > x1) was filled from rows sliced from
/// past the window's end (`Raster::fill`).
#[test]
fn mesh_fill_past_the_window_seed_2467() {
    let frames = [((214, 135), &S2467_PTS0, &S2467_SHAPE0), ((191, 166), &S2467_PTS1, &S2467_PTS1)];
    assert_eq!(compose_all((27, 197), &S2467_PHOTO, &S2467_FIRST, &frames), 0b11);
}

/// A box whose coordinates are finite but whose fit overflows `f32` is refused, not fitted to ∞.
#[test]
fn fit_to_box_refuses_an_overflowing_box() {
    assert!(fit_to_box(265.6, -f32::MAX, 254.8, 62.1).is_err());
    assert!(fit_to_box(f32::MAX, 0.0, -f32::MAX, 20.0).is_err());
    let m = fit_to_box(10.0, 20.0, 60.0, 40.0).unwrap();
    assert!(m.0.iter().all(|p| p.is_finite()));
}

fn tracker(w: usize, h: usize, m: &MouthPoints) -> Result<Tracker, talkface::CoreError> {
    let img = gray(w, h);
    let params = TrackerParams { mode: TrackMode::Robust, ..TrackerParams::default() };
    Tracker::new(RgbaView::new("reference frame", &img, w, h).unwrap(), m, params)
}

/// A mouth far wider than the frame sized the tracker's buffers by it
/// (an allocation of hundreds of terabytes, which aborts); a point at
/// −3.4e38 gave non-finite shape points once a head was applied. Both are
/// refused; points off the frame, even far off a tiny one, are still accepted.
#[test]
fn tracker_refuses_points_far_off_the_frame() {
    let m = fit_to_box(20.0, 40.0, 80.0, 60.0).unwrap();
    assert!(tracker(100, 100, &m).is_ok());
    let mut wide = m;
    wide[P::P8_3] = Pt::new(1e9, 50.0);
    let e = tracker(100, 100, &wide).expect_err("a mouth 1e9 px wide is refused");
    assert!(e.to_string().contains("8.3"), "{e}");
    let mut far = m;
    far[P::P2_5].y = -f32::MAX;
    assert!(tracker(100, 100, &far).is_err());
    let mut off = m;
    off[P::P10_8] = Pt::new(-30.0, 50.0);
    off[P::P2_1].y = 140.0;
    assert!(tracker(100, 100, &off).is_ok(), "points off the frame are kept");
    assert!(tracker(4, 4, &m).is_ok(), "a mouth far off a tiny frame is kept");
}
