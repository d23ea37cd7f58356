//! The thin wasm-bindgen layer: converts JS values to the engine's types and
//! errors to JS exceptions. No algorithm lives here.

use wasm_bindgen::prelude::*;

use crate::error::CoreError;
use crate::points::{self, MouthPoints, Pt, P};

fn js_err(e: CoreError) -> JsError {
    JsError::new(&e.to_string())
}

/// Installs a panic hook that logs to the console. No user input reaches a
/// panic; this is for engine bugs only.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&format!("talkface engine bug: {info}").into());
    }));
}

/// The point model as JSON: names (index order), left/right partners,
/// mid-line points, groups and the template, for the UI.
#[wasm_bindgen(js_name = pointModel)]
pub fn point_model() -> String {
    let q = |s: &str| format!("\"{s}\"");
    let names: Vec<String> = points::NAMES.iter().map(|n| q(n)).collect();
    let partners: Vec<String> =
        points::PARTNERS.iter().map(|(l, r)| format!("[{},{}]", q(l.name()), q(r.name()))).collect();
    let midline: Vec<String> = points::MIDLINE.iter().map(|p| q(p.name())).collect();
    let groups: Vec<String> = points::ALL.iter().map(|p| q(&format!("{:?}", p.group()))).collect();
    let template: Vec<String> = points::TEMPLATE.iter().map(|(x, y)| format!("[{x},{y}]")).collect();
    format!(
        "{{\"names\":[{}],\"partners\":[{}],\"midline\":[{}],\"groups\":[{}],\"template\":[{}]}}",
        names.join(","),
        partners.join(","),
        midline.join(","),
        groups.join(","),
        template.join(",")
    )
}

/// The template fitted to a box drawn around the lips; 52 numbers (x, y per point).
#[wasm_bindgen(js_name = fitTemplateToBox)]
pub fn fit_template_to_box(x0: f32, y0: f32, x1: f32, y1: f32) -> Result<Vec<f32>, JsError> {
    points::fit_to_box(x0, y0, x1, y1).map(|m| m.to_flat()).map_err(js_err)
}

/// Completes a partial point set. `names` and `xy` are parallel: name i has
/// coordinates xy[2i], xy[2i+1]. Unknown names are an error.
#[wasm_bindgen(js_name = fillPoints)]
pub fn fill_points(names: Vec<String>, xy: &[f32]) -> Result<Vec<f32>, JsError> {
    if xy.len() != names.len() * 2 {
        return Err(JsError::new("fillPoints: need two coordinates per name"));
    }
    let mut given = Vec::with_capacity(names.len());
    for (i, n) in names.iter().enumerate() {
        let p = P::from_name(n).ok_or_else(|| JsError::new(&format!("unknown point name \"{n}\"")))?;
        given.push((p, Pt::new(xy[2 * i], xy[2 * i + 1])));
    }
    points::fill_from_partial(&given).map(|m| m.to_flat()).map_err(js_err)
}

/// The symmetry adjustment (§4.2.2): x mirrored about the mid-line, y kept.
#[wasm_bindgen]
pub fn symmetrize(xy: &[f32]) -> Result<Vec<f32>, JsError> {
    MouthPoints::from_flat(xy).map(|m| m.symmetrized().to_flat()).map_err(js_err)
}

/// Warnings about points dragged into nonsense, one per line (empty string when fine).
#[wasm_bindgen(js_name = pointProblems)]
pub fn point_problems(xy: &[f32], width: u32, height: u32) -> Result<String, JsError> {
    let m = MouthPoints::from_flat(xy).map_err(js_err)?;
    Ok(m.problems(width as usize, height as usize).join("\n"))
}
