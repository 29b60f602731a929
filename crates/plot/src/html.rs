//! The interactive view: one self-contained HTML page (three.js and the run's data inside
//! it, nothing fetched when it is opened) with the surface mesh, its wire-frame, the path,
//! its markers and the frame carried along it, rotatable, with a time slider.

use super::{PlotError, Scene, mesh};
use serde_json::{Value, json};

/// three.js r170 (`build/three.module.min.js` of the npm package `three@0.170.0`,
/// unmodified; MIT licence, `assets/three-LICENSE.txt`, repeated in every page).
static THREE: &str = include_str!("../assets/three.module.min.js");
static THREE_LICENSE: &str = include_str!("../assets/three-LICENSE.txt");
/// The page's own script.
static VIEW: &str = include_str!("../assets/view.js");

/// Steps of the position grid per half side of the scene (positions are sent as
/// integers, `origin + quantum * k`: far below a pixel at any size a page is drawn at).
const STEPS: f64 = 50_000.0;

fn escape_html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page for `scene`, its 3D view `size` pixels (width, height).
pub(crate) fn page(scene: &Scene, size: (u32, u32)) -> Result<String, PlotError> {
    if scene.path.is_empty() {
        return Err(PlotError::Empty(format!("no point in `{}`", scene.title)));
    }
    if size.0 == 0 || size.1 == 0 {
        return Err(PlotError::Empty("the view has zero size".into()));
    }
    let bounds = mesh::bounds(&scene.surface, &scene.path);
    let surface = mesh::isosurface(&scene.surface, &bounds, mesh::CELLS);
    let wire = mesh::wireframe(&scene.surface, &surface, &bounds);
    let (centre, half) = mesh::cube(&wire, &scene.path);
    let origin = bounds.centre();
    let quantum = half / STEPS;
    let grid = |points: &mut dyn Iterator<Item = &[f64; 3]>| -> Value {
        Value::from(
            points
                .flat_map(|p| {
                    p.iter()
                        .zip(&origin)
                        .map(|(x, o)| ((x - o) / quantum).round() as i64)
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<i64>>(),
        )
    };
    let radius = surface
        .vertices
        .iter()
        .chain(&scene.path)
        .map(|p| {
            p.iter()
                .zip(&centre)
                .map(|(x, c)| (x - c) * (x - c))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    let unit = |v: f64| (v * 1000.0).round() as i64;
    let data = json!({
        "title": scene.title,
        "size": [size.0, size.1],
        "origin": origin,
        "quantum": quantum,
        "centre": centre,
        "half": half,
        "radius": if radius > 0.0 { radius } else { half },
        "mesh": {
            "positions": grid(&mut surface.vertices.iter()),
            "normals": surface.normals.iter().flatten().map(|&c| unit(c)).collect::<Vec<_>>(),
            "triangles": surface.triangles.iter().flatten().collect::<Vec<_>>(),
        },
        "wire": wire.iter().map(|l| grid(&mut l.iter())).collect::<Vec<_>>(),
        "times": scene.times,
        "path": grid(&mut scene.path.iter()),
        "frames": scene.frames.iter().flatten().flatten().map(|&c| unit(c) as f64 / 1000.0).collect::<Vec<_>>(),
        "start": scene.start,
        "goal": scene.goal,
        "switches": scene.switches,
    });
    // `<` only occurs inside JSON strings, where `\u003c` is the same text and cannot end
    // the script element.
    let data = data.to_string().replace('<', "\\u003c");
    let title = escape_html(&scene.title);
    let [a, b, c] = &scene.frame_labels;
    let (a, b, c) = (escape_html(a), escape_html(b), escape_html(c));
    let goal = escape_html(&scene.goal_label);
    let switch_entry = if scene.switches.is_empty() {
        String::new()
    } else {
        "<span><i class=\"dot\" style=\"background:#fff\"></i>switch</span>".to_owned()
    };
    let (w, h) = size;
    Ok(format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<!--
The page embeds three.js r170 (https://threejs.org), under this licence:

{THREE_LICENSE}-->
<style>
body {{ font: 14px sans-serif; margin: 12px; color: #222; }}
h1 {{ font-size: 17px; font-weight: normal; margin: 0 0 8px; }}
#view {{ width: {w}px; height: {h}px; border: 1px solid #ddd; }}
#view canvas {{ display: block; cursor: grab; }}
#controls {{ width: {w}px; display: flex; gap: 10px; align-items: center; margin-top: 6px; }}
#time {{ flex: 1; }}
#legend span {{ margin-right: 14px; white-space: nowrap; }}
#legend i {{ display: inline-block; vertical-align: middle; margin-right: 5px; }}
.line {{ width: 20px; height: 3px; }}
.dot {{ width: 9px; height: 9px; border-radius: 50%; border: 1px solid #000; }}
#status {{ color: #666; }}
</style>
</head>
<body data-state="loading">
<h1>{title}</h1>
<div id="view"></div>
<div id="controls"><button id="play" type="button">play</button><input id="time" type="range" min="0" max="0" value="0" aria-label="time"><span id="clock"></span></div>
<p id="legend"><span><i class="line" style="background:#e6550d"></i>path</span><span><i class="dot" style="background:#111"></i>start</span><span><b style="margin-right:5px">&#x2715;</b>{goal}</span>{switch_entry}<span><i class="line" style="background:#d62728"></i>{a}</span><span><i class="line" style="background:#2ca02c"></i>{b}</span><span><i class="line" style="background:#1f77b4"></i>{c}</span></p>
<p id="status">Drag to rotate, wheel to zoom, double-click to reset; the slider picks the time.</p>
<noscript>This view needs JavaScript.</noscript>
<script id="three-js" type="text/plain">{THREE}</script>
<script id="chaplygin-data" type="application/json">{data}</script>
<script type="module">
{VIEW}</script>
</body>
</html>
"#
    ))
}

#[cfg(test)]
mod tests {
    /// The embedded scripts are raw text inside `<script>` elements: none of them may
    /// hold what would end that element early or change how it is read.
    #[test]
    fn the_embedded_scripts_cannot_end_their_elements() {
        for text in [super::THREE, super::VIEW] {
            let lower = text.to_ascii_lowercase();
            assert!(!lower.contains("</script") && !lower.contains("<!--"));
        }
        assert!(!super::THREE_LICENSE.contains("--"));
    }
}
