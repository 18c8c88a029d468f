//! Pictures of a rigid-body run: the bodies' poses frame by frame (JSON, for any player), and an
//! animated SVG of the robot rendered from them.

use std::fmt::Write as _;

use crate::{Run, Sample};

/// Frames per second of simulated time.
pub const FPS: f64 = 25.0;

/// The samples nearest to each frame's time, `FPS` frames per simulated second.
fn frames(run: &Run) -> Vec<Sample> {
    let Some(last) = run.samples.last() else {
        return Vec::new();
    };
    let count = (last.t * FPS).floor() as usize + 1;
    let mut out = Vec::with_capacity(count);
    let mut i = 0;
    for f in 0..count {
        let t = f as f64 / FPS;
        while i + 1 < run.samples.len() && run.samples[i + 1].t <= t {
            i += 1;
        }
        out.push(run.samples[i]);
    }
    out
}

/// The poses as JSON: the bodies' sizes (m), then one frame per `1/FPS` s of simulated time
/// with each body's centre `[x, y, z]` (m, the plate's surface at `y = 0`) and which stops
/// hold the body.
pub fn poses_json(run: &Run) -> String {
    let g = &run.geometry;
    let centre = 0.5 * (g.ends[0] + g.ends[1]);
    let mut s = String::new();
    let _ = write!(
        s,
        "{{\"fps\": {FPS}, \"body\": {{\"size\": {:?}}}, \"platform\": {{\"size\": {:?}}}, \"stops\": [{}], \"frames\": [",
        g.body,
        g.platform,
        g.stops
            .iter()
            .map(|s| s.map_or("null".to_string(), |v| v.to_string()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (k, f) in frames(run).iter().enumerate() {
        let _ = write!(
            s,
            "{}\n  {{\"t\": {}, \"body\": [{}, {}, 0], \"platform\": [{}, {}, 0], \"engaged\": [{}, {}]}}",
            if k == 0 { "" } else { "," },
            f.t,
            f.x1,
            f.y[0],
            f.x2 + centre,
            f.y[1],
            f.engaged[0],
            f.engaged[1]
        );
    }
    s.push_str("\n]}\n");
    s
}

/// An animated SVG of the run, `FPS` frames per simulated second played in real time: the
/// camera follows the platform, the plate (marked every 0.1 m) slides under it, the main
/// spring is drawn between the platform's rear post and the body, and each restricting plate
/// turns red while it holds the body. Lengths along the track are to scale; heights are not
/// (the platform is a few millimetres thick), which the caption says.
pub fn animated_svg(run: &Run, title: &str) -> String {
    let g = &run.geometry;
    let frames = frames(run);
    // The frames are instants 1/FPS apart from 0: the animation lasts the run.
    let duration = (frames.len().max(2) - 1) as f64 / FPS;
    let (w, h) = (900.0, 260.0);
    let length = g.ends[1] - g.ends[0];
    let scale = 0.9 * w / length; // px per m along the track
    let x_px = |u: f64| 0.05 * w + (u - g.ends[0]) * scale; // u relative to the platform
    let ground_y = 190.0;
    let (plat_h, body_px) = (16.0, (g.body[0] * scale).max(10.0));
    let body_h = 30.0;
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n\
         <text x=\"{}\" y=\"24\" text-anchor=\"middle\" font-size=\"16\">{}</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"11\" fill=\"#555\">lengths along the track to scale ({:.0} px per m; the body drawn at least 10 px wide), heights not; the stops are springs, drawn as plates; the camera follows the platform; plate marks every 0.1 m; {} s simulated, shown in real time</text>\n",
        w / 2.0,
        escape(title),
        w / 2.0,
        h - 12.0,
        scale,
        fmt(duration)
    );
    // The plate's marks slide under the camera: x2 drives them backwards.
    let values = |f: &dyn Fn(&Sample) -> String| frames.iter().map(f).collect::<Vec<_>>().join(";");
    let spacing = 0.1 * scale;
    let _ = write!(
        s,
        "<line x1=\"0\" y1=\"{ground_y}\" x2=\"{w}\" y2=\"{ground_y}\" stroke=\"#444\" stroke-width=\"2\"/>\n<g>\n"
    );
    let marks = (w / spacing).ceil() as i64 + 2;
    for k in -1..marks {
        let x = k as f64 * spacing;
        let _ = writeln!(
            s,
            "<line x1=\"{x:.2}\" y1=\"{ground_y}\" x2=\"{:.2}\" y2=\"{}\" stroke=\"#888\"/>",
            x - 6.0,
            ground_y + 10.0
        );
    }
    let _ = writeln!(
        s,
        "<animateTransform attributeName=\"transform\" type=\"translate\" dur=\"{}s\" repeatCount=\"indefinite\" values=\"{}\"/>\n</g>",
        fmt(duration),
        values(&|f| format!("{:.2},0", -(f.x2 * scale).rem_euclid(spacing)))
    );
    // The platform, its rear post, the restricting plates.
    let top = ground_y - plat_h;
    let _ = writeln!(
        s,
        "<rect x=\"{:.2}\" y=\"{top}\" width=\"{:.2}\" height=\"{plat_h}\" fill=\"#9aa7b4\" stroke=\"#333\"/>",
        x_px(g.ends[0]),
        length * scale
    );
    let post = x_px(g.ends[0]) + 4.0;
    let _ = writeln!(
        s,
        "<rect x=\"{post:.2}\" y=\"{}\" width=\"6\" height=\"{body_h}\" fill=\"#555\"/>",
        top - body_h
    );
    for (k, stop) in g.stops.iter().enumerate() {
        let Some(threshold) = stop else { continue };
        let face = if k == 0 {
            x_px(*threshold) + body_px / 2.0
        } else {
            x_px(*threshold) - body_px / 2.0 - 4.0
        };
        let _ = writeln!(
            s,
            "<rect x=\"{face:.2}\" y=\"{}\" width=\"4\" height=\"{}\" fill=\"#777\">\n<animate attributeName=\"fill\" dur=\"{}s\" repeatCount=\"indefinite\" calcMode=\"discrete\" values=\"{}\"/>\n</rect>",
            top - body_h - 6.0,
            body_h + 6.0,
            fmt(duration),
            values(&|f| if f.engaged[k] { "#d62728".into() } else { "#777".into() })
        );
    }
    // The body and the spring from the post to its rear face.
    let body_x = |f: &Sample| x_px(f.x1 - f.x2) - body_px / 2.0;
    let _ = writeln!(
        s,
        "<rect y=\"{}\" width=\"{body_px:.2}\" height=\"{body_h}\" fill=\"#1f77b4\" stroke=\"#123\">\n<animate attributeName=\"x\" dur=\"{}s\" repeatCount=\"indefinite\" values=\"{}\"/>\n</rect>",
        top - body_h,
        fmt(duration),
        values(&|f| format!("{:.2}", body_x(f)))
    );
    let coils = 12;
    let spring = |f: &Sample| {
        let (x0, x1) = (post + 6.0, body_x(f));
        let y = top - body_h / 2.0;
        let mut pts = vec![format!("{x0:.2},{y:.2}")];
        for i in 1..2 * coils {
            let x = x0 + (x1 - x0) * i as f64 / (2 * coils) as f64;
            let dy = if i % 2 == 0 { 6.0 } else { -6.0 };
            pts.push(format!("{x:.2},{:.2}", y + dy));
        }
        pts.push(format!("{x1:.2},{y:.2}"));
        pts.join(" ")
    };
    let _ = writeln!(
        s,
        "<polyline fill=\"none\" stroke=\"#2ca02c\" stroke-width=\"1.5\" points=\"{}\">\n<animate attributeName=\"points\" dur=\"{}s\" repeatCount=\"indefinite\" values=\"{}\"/>\n</polyline>",
        frames.first().map(spring).unwrap_or_default(),
        fmt(duration),
        values(&spring)
    );
    s.push_str("</svg>\n");
    s
}

fn fmt(v: f64) -> String {
    format!("{v:.3}")
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
