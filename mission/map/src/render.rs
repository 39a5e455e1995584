//! Draws a map layout as SVG: free space, walls, obstacles, landmarks with their observable
//! areas and near zones, the graph's arcs, the start, and optional robot trajectories (a
//! polyline and a small triangle every few steps, as in the paper's Figs. 12-14).
//!
//! One SVG unit is one world centimetre. World y points north and SVG y points down, so every
//! y is flipped about the top of the picture. Pure: returns the document as a string.

use crate::drawing::MapLayout;
use driver_sim::Pose;
use frames::LandmarkId;
use nalgebra::Point2;
use std::fmt::Write;

/// One robot trajectory to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Shown in the legend.
    pub label: String,
    /// The robot's pose at each step, in order.
    pub poses: Vec<Pose>,
    /// A triangle is drawn at every `marker_every`-th pose (0: none). The paper uses 5.
    pub marker_every: usize,
    /// CSS colour; `None` picks one from a palette by the trajectory's index.
    pub colour: Option<String>,
}

impl Trajectory {
    /// A trajectory with a triangle every 5 steps and a palette colour.
    pub fn new(label: impl Into<String>, poses: Vec<Pose>) -> Trajectory {
        Trajectory {
            label: label.into(),
            poses,
            marker_every: 5,
            colour: None,
        }
    }
}

/// What to draw over the map.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlays {
    /// A caption at the top.
    pub title: Option<String>,
    /// The start pose; `None` draws the drawn start marker without a heading.
    pub start: Option<Pose>,
    /// The landmark path, highlighted along its arcs.
    pub path: Vec<LandmarkId>,
    /// Robot trajectories.
    pub trajectories: Vec<Trajectory>,
}

const PALETTE: [&str; 6] = [
    "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
];

/// Space around the map, cm.
const MARGIN_CM: f64 = 40.0;
/// Room at the top for the title and scale bar, cm.
const HEADER_CM: f64 = 50.0;
/// Picture pixels per world centimetre.
const PIXELS_PER_CM: f64 = 0.8;

/// The layout and overlays as a standalone SVG document.
pub fn svg(layout: &MapLayout, overlays: &Overlays) -> String {
    let (min, max) = bounds(layout, overlays);
    let width = max.x - min.x + 2.0 * MARGIN_CM;
    let height = max.y - min.y + 2.0 * MARGIN_CM + HEADER_CM;
    // World point to SVG point.
    let top = max.y + MARGIN_CM + HEADER_CM;
    let left = min.x - MARGIN_CM;
    let at = |p: Point2<f64>| (p.x - left, top - p.y);

    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {width:.1} {height:.1}" font-family="sans-serif">"#,
        width * PIXELS_PER_CM,
        height * PIXELS_PER_CM,
    );
    let _ = writeln!(
        out,
        r#"<rect x="0" y="0" width="{width:.1}" height="{height:.1}" fill="white"/>"#
    );

    // Free space: the corridor rectangles and the junction squares.
    let half = layout.options.corridor_width_cm / 2.0;
    out.push_str("<g fill=\"#ececec\">\n");
    for corridor in &layout.corridors {
        rect(&mut out, at, corridor.min, corridor.max, "");
    }
    for node in layout.graph.nodes() {
        let offset = nalgebra::Vector2::new(half, half);
        rect(
            &mut out,
            at,
            node.position - offset,
            node.position + offset,
            "",
        );
    }
    out.push_str("</g>\n");

    // Observable areas.
    out.push_str("<g fill=\"#ffb000\" fill-opacity=\"0.12\" stroke=\"#ffb000\" stroke-opacity=\"0.5\" stroke-width=\"1\">\n");
    for landmark in &layout.world.landmarks {
        let (x, y) = at(landmark.position);
        let _ = writeln!(
            out,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}"/>"#,
            landmark.observable_radius_cm
        );
    }
    out.push_str("</g>\n");

    // Walls (obstacle edges included), then obstacles filled.
    out.push_str("<g stroke=\"black\" stroke-width=\"3\" stroke-linecap=\"square\">\n");
    for wall in &layout.world.walls {
        let (x1, y1) = at(wall.a);
        let (x2, y2) = at(wall.b);
        let _ = writeln!(
            out,
            r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}"/>"#
        );
    }
    out.push_str("</g>\n<g fill=\"#555\">\n");
    for obstacle in &layout.obstacles {
        rect(&mut out, at, obstacle.min(), obstacle.max(), "");
    }
    out.push_str("</g>\n");

    // Graph arcs, thin and dashed; the path's arcs underneath, wide and pale.
    out.push_str("<g stroke=\"#d62728\" stroke-opacity=\"0.25\" stroke-width=\"14\" stroke-linecap=\"round\">\n");
    for pair in overlays.path.windows(2) {
        if let (Some(a), Some(b)) = (layout.graph.node(pair[0]), layout.graph.node(pair[1])) {
            line(&mut out, at, a.position, b.position);
        }
    }
    out.push_str("</g>\n<g stroke=\"#1f4e9c\" stroke-width=\"1.5\" stroke-dasharray=\"8 6\">\n");
    for arc in layout.graph.arcs() {
        if let (Some(a), Some(b)) = (layout.graph.node(arc.from), layout.graph.node(arc.to)) {
            line(&mut out, at, a.position, b.position);
        }
    }
    out.push_str("</g>\n");

    // Near zones and landmarks with their IDs.
    out.push_str("<g fill=\"none\" stroke=\"#b36b00\" stroke-width=\"1.5\">\n");
    for landmark in &layout.world.landmarks {
        let (x, y) = at(landmark.position);
        let _ = writeln!(
            out,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}"/>"#,
            landmark.near_radius_cm
        );
    }
    out.push_str("</g>\n");
    for landmark in &layout.world.landmarks {
        let (x, y) = at(landmark.position);
        let _ = writeln!(
            out,
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"11\" fill=\"black\"/>\n<text x=\"{x:.1}\" \
             y=\"{:.1}\" font-size=\"15\" font-weight=\"bold\" fill=\"white\" \
             text-anchor=\"middle\">{}</text>",
            y + 5.0,
            landmark.id
        );
    }

    // Trajectories: a polyline and a triangle every few steps.
    for (index, trajectory) in overlays.trajectories.iter().enumerate() {
        let colour = trajectory
            .colour
            .clone()
            .unwrap_or_else(|| PALETTE[index % PALETTE.len()].to_owned());
        let colour = escape(&colour);
        let points: Vec<String> = trajectory
            .poses
            .iter()
            .map(|pose| {
                let (x, y) = at(pose.position);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.5" stroke-opacity="0.8"/>"#,
            points.join(" ")
        );
        if trajectory.marker_every > 0 {
            let _ = writeln!(
                out,
                r#"<g fill="none" stroke="{colour}" stroke-width="1.2">"#
            );
            for pose in trajectory.poses.iter().step_by(trajectory.marker_every) {
                triangle(&mut out, at, pose, 9.0, "");
            }
            out.push_str("</g>\n");
        }
    }

    // The start.
    let start = overlays.start.unwrap_or(Pose {
        position: layout.start.position,
        heading_rad: layout.start.heading_rad.unwrap_or(0.0),
    });
    let show_heading = overlays.start.is_some() || layout.start.heading_rad.is_some();
    if show_heading {
        triangle(
            &mut out,
            at,
            &start,
            16.0,
            r##" fill="#2ca02c" stroke="black" stroke-width="1""##,
        );
    } else {
        let (x, y) = at(start.position);
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="9" fill="#2ca02c" stroke="black" stroke-width="1"/>"##
        );
    }
    let (x, y) = at(start.position);
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="14" fill="black">Start</text>"#,
        x + 14.0,
        y - 14.0
    );

    // Header: title, legend, a 1 m scale bar.
    let mut header_x = 10.0;
    if let Some(title) = &overlays.title {
        let _ = writeln!(
            out,
            r#"<text x="10" y="24" font-size="20" fill="black">{}</text>"#,
            escape(title)
        );
        header_x += 12.0 * title.chars().count() as f64 + 20.0;
    }
    for (index, trajectory) in overlays.trajectories.iter().enumerate() {
        let colour = trajectory
            .colour
            .clone()
            .unwrap_or_else(|| PALETTE[index % PALETTE.len()].to_owned());
        let _ = writeln!(
            out,
            r#"<rect x="{header_x:.1}" y="12" width="16" height="12" fill="{}"/><text x="{:.1}" y="24" font-size="14">{}</text>"#,
            escape(&colour),
            header_x + 20.0,
            escape(&trajectory.label)
        );
        header_x += 30.0 + 8.0 * trajectory.label.chars().count() as f64;
    }
    let bar_x = (width - 120.0).max(header_x);
    let _ = writeln!(
        out,
        r#"<line x1="{bar_x:.1}" y1="30" x2="{:.1}" y2="30" stroke="black" stroke-width="3"/><text x="{:.1}" y="22" font-size="13" text-anchor="middle">1 m</text>"#,
        bar_x + 100.0,
        bar_x + 50.0
    );
    out.push_str("</svg>\n");
    out
}

/// The smallest box holding the walls, observable areas and trajectories, world cm.
fn bounds(layout: &MapLayout, overlays: &Overlays) -> (Point2<f64>, Point2<f64>) {
    let points = layout
        .world
        .walls
        .iter()
        .flat_map(|wall| [wall.a, wall.b])
        .chain(layout.world.landmarks.iter().flat_map(|l| {
            let r = l.observable_radius_cm;
            [
                l.position - nalgebra::Vector2::new(r, r),
                l.position + nalgebra::Vector2::new(r, r),
            ]
        }))
        .chain(
            overlays
                .trajectories
                .iter()
                .flat_map(|t| t.poses.iter().map(|pose| pose.position)),
        )
        .filter(|p| p.x.is_finite() && p.y.is_finite());
    let mut min = Point2::new(f64::INFINITY, f64::INFINITY);
    let mut max = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in points {
        min = Point2::new(min.x.min(p.x), min.y.min(p.y));
        max = Point2::new(max.x.max(p.x), max.y.max(p.y));
    }
    if min.x > max.x {
        return (Point2::origin(), Point2::new(100.0, 100.0));
    }
    (min, max)
}

fn rect(
    out: &mut String,
    at: impl Fn(Point2<f64>) -> (f64, f64),
    min: Point2<f64>,
    max: Point2<f64>,
    attributes: &str,
) {
    let (x, y) = at(Point2::new(min.x, max.y));
    let _ = writeln!(
        out,
        r#"<rect x="{x:.1}" y="{y:.1}" width="{:.1}" height="{:.1}"{attributes}/>"#,
        max.x - min.x,
        max.y - min.y
    );
}

fn line(out: &mut String, at: impl Fn(Point2<f64>) -> (f64, f64), a: Point2<f64>, b: Point2<f64>) {
    let (x1, y1) = at(a);
    let (x2, y2) = at(b);
    let _ = writeln!(
        out,
        r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}"/>"#
    );
}

/// A triangle at `pose` pointing along its heading, `size` cm from tip to base.
fn triangle(
    out: &mut String,
    at: impl Fn(Point2<f64>) -> (f64, f64),
    pose: &Pose,
    size: f64,
    attributes: &str,
) {
    let forward = pose.forward();
    let right = nalgebra::Vector2::new(forward.y, -forward.x);
    let c = pose.position;
    let corners = [
        c + forward * (0.6 * size),
        c - forward * (0.4 * size) + right * (0.4 * size),
        c - forward * (0.4 * size) - right * (0.4 * size),
    ];
    let points: Vec<String> = corners
        .iter()
        .map(|&p| {
            let (x, y) = at(p);
            format!("{x:.1},{y:.1}")
        })
        .collect();
    let _ = writeln!(
        out,
        r#"<polygon points="{}"{attributes}/>"#,
        points.join(" ")
    );
}

/// Escapes text for SVG content and attribute values.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drawing::{DrawingOptions, parse_drawing};

    fn layout() -> MapLayout {
        parse_drawing(
            "1>-o-2\n     |\n     |\n     3\n",
            &DrawingOptions::default(),
        )
        .unwrap()
    }

    #[test]
    fn the_picture_has_every_wall_landmark_and_obstacle() {
        let layout = layout();
        let svg = svg(&layout, &Overlays::default());
        assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(svg.trim_end().ends_with("</svg>"));
        // Walls, graph arcs and the scale bar are lines.
        let lines = svg.matches("<line ").count();
        assert_eq!(
            lines,
            layout.world.walls.len() + layout.graph.arcs().len() + 1
        );
        for id in ["1", "2", "3"] {
            assert!(svg.contains(&format!(">{id}</text>")), "{id}");
        }
        // Observable area, near zone and marker per landmark.
        assert_eq!(svg.matches("<circle ").count(), 3 * 3);
        assert!(svg.contains(r##"fill="#555""##));
    }

    #[test]
    fn y_is_flipped_so_north_is_up() {
        let layout = layout();
        let svg = svg(&layout, &Overlays::default());
        let y_of = |id: &str| -> f64 {
            let marker = format!(">{id}</text>");
            let end = svg.find(&marker).unwrap();
            let before = &svg[..end];
            let y_at = before.rfind(" y=\"").unwrap() + 4;
            before[y_at..].split('"').next().unwrap().parse().unwrap()
        };
        // Landmark 1 is north of 3, so it is higher up in the picture (smaller SVG y).
        assert!(y_of("1") < y_of("3"));
    }

    #[test]
    fn trajectories_get_a_polyline_and_a_triangle_every_fifth_step() {
        let layout = layout();
        let poses: Vec<Pose> = (0..12)
            .map(|i| Pose {
                position: Point2::new(f64::from(i) * 10.0, 150.0),
                heading_rad: std::f64::consts::FRAC_PI_2,
            })
            .collect();
        let overlays = Overlays {
            title: Some("PF <worst> & co".to_owned()),
            start: Some(poses[0]),
            path: layout
                .graph
                .shortest_path(LandmarkId(1), LandmarkId(3))
                .unwrap(),
            trajectories: vec![Trajectory::new("PF", poses)],
        };
        let svg = svg(&layout, &overlays);
        assert_eq!(svg.matches("<polyline ").count(), 1);
        // Steps 0, 5, 10, plus the start triangle.
        assert_eq!(svg.matches("<polygon ").count(), 4);
        assert!(svg.contains("PF &lt;worst&gt; &amp; co"));
        assert!(!svg.contains("<worst>"));
    }
}
