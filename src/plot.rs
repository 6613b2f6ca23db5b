//! Figures, PNG and SVG, drawn with plotters and the bundled DejaVu Sans
//! (`assets/fonts`, nothing from the system): `dusty plot DIR` redraws them from the
//! CSVs of a run folder or a sweep folder, and `dusty sweep` draws them when it ends.
//!
//! From a sweep (`sweep.csv`, and the run folders under `runs/`):
//! - `error_vs_time_<metric>`: error against the reference over wall time, log-log, one
//!   curve per method (each point the mean over seeds of one parameter set), the Pareto
//!   front (no other point both faster and more accurate) and the noise floor;
//! - `time_vs_factor`: wall time against the probe factor F (the paper's figures 1, 2);
//! - and, one curve per method and parameter set (its first seed), the figures of a run.
//!
//! From a run (or for each method of a sweep): `angles` (histogram of the angle between
//! relative velocity and line of centres, figure 3), `dissipation` (energy dissipated in
//! pair and wall collisions against time, figure 4), `surface_intensity`,
//! `surface_normal_velocity`, `surface_energy_flux` (against polar angle, figures 5-7),
//! `collisions_near_away` (pair collisions near and away from the surface, figures 8-10).

use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y), in data units.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub kind: Kind,
}

/// How a curve is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Coloured line with markers.
    Line,
    /// Coloured markers only.
    Markers,
    /// A thin black line with hollow rings round its points (the Pareto front), under
    /// the other curves.
    Front,
    /// A grey dashed line (a noise floor).
    Floor,
}

/// A figure: axes, curves and where it goes.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File name without extension.
    pub name: String,
    /// Caption.
    pub title: String,
    /// Axis labels.
    pub x_label: String,
    /// Axis labels.
    pub y_label: String,
    /// Logarithmic axes (points with a non-positive coordinate are left out).
    pub log_x: bool,
    /// Logarithmic axes.
    pub log_y: bool,
    /// The curves.
    pub series: Vec<Series>,
    /// Labels of integer y positions (a categorical axis, drawn as rows), if any.
    pub y_names: Vec<String>,
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // the bundled file is a valid TrueType font: a failure here is a build defect
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A tick label: 3 significant digits, trailing zeros dropped, exponent form outside
/// [1e-2, 1e4).
fn tick(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return format!("{m}e{e}");
    }
    let digits = if a == 0.0 {
        0
    } else {
        (2 - a.log10().floor() as i32).max(0) as usize
    };
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A curve in plot coordinates: label, points, kind.
type Curve = (String, Vec<(f64, f64)>, Kind);

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    fig: &Figure,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let tx = |v: f64| if fig.log_x { v.log10() } else { v };
    let ty = |v: f64| if fig.log_y { v.log10() } else { v };
    let ok = |&(x, y): &(f64, f64)| {
        x.is_finite() && y.is_finite() && (!fig.log_x || x > 0.0) && (!fig.log_y || y > 0.0)
    };
    let series: Vec<Curve> = fig
        .series
        .iter()
        .map(|s| {
            (
                s.label.clone(),
                s.points
                    .iter()
                    .filter(|p| ok(p))
                    .map(|&(x, y)| (tx(x), ty(y)))
                    .collect(),
                s.kind,
            )
        })
        .collect();
    let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.1.iter().copied()).collect();
    let range = |v: Vec<f64>| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 * lo.abs().max(1e-300) {
            (lo - 0.5, hi + 0.5)
        } else {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
    };
    let categorical = !fig.y_names.is_empty();
    let (x0, x1) = range(all.iter().map(|p| p.0).collect());
    let (y0, y1) = if categorical {
        (-0.5, fig.y_names.len() as f64 - 0.5)
    } else {
        range(all.iter().map(|p| p.1).collect())
    };
    let longest = fig.y_names.iter().map(|n| n.len()).max().unwrap_or(0) as u32;
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(if categorical { 20 + 8 * longest } else { 72 })
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let fmt_x = |v: &f64| tick(if fig.log_x { 10f64.powf(*v) } else { *v });
    let fmt_y = |v: &f64| {
        if categorical {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < fig.y_names.len() {
                return fig.y_names[k as usize].clone();
            }
            return String::new();
        }
        tick(if fig.log_y { 10f64.powf(*v) } else { *v })
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .x_labels(8)
        .y_labels(if categorical {
            fig.y_names.len() + 1
        } else {
            8
        })
        .label_style(("sans-serif", 14));
    if categorical {
        mesh.disable_y_mesh();
    }
    mesh.draw()?;
    // the front first, under the coloured curves
    let mut order: Vec<usize> = (0..series.len()).collect();
    order.sort_by_key(|&i| series[i].2 != Kind::Front);
    let mut colour = 0;
    for i in order {
        let (label, pts, kind) = &series[i];
        match kind {
            Kind::Front => {
                let style = ShapeStyle::from(&BLACK).stroke_width(1);
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), style))?
                    .label(label)
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 8, style)))?;
            }
            Kind::Floor => {
                let grey = RGBColor(120, 120, 120);
                let style = ShapeStyle::from(&grey).stroke_width(2);
                chart
                    .draw_series(DashedLineSeries::new(pts.iter().copied(), 10, 6, style))?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2))
                    });
            }
            Kind::Markers | Kind::Line => {
                let color = Palette99::pick(colour).to_rgba();
                colour += 1;
                let style = ShapeStyle::from(&color).stroke_width(2);
                if *kind == Kind::Markers {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 4, style.filled())))?
                        .label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                } else {
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), style))?
                        .label(label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, style.filled())))?;
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(if categorical {
            SeriesLabelPosition::MiddleMiddle
        } else {
            SeriesLabelPosition::UpperRight
        })
        .draw()?;
    root.present()?;
    Ok(())
}

/// Writes `fig` as `dir/<name>.png` (1000 x 650) and `.svg`; the two paths.
pub fn save(fig: &Figure, dir: &Path) -> std::io::Result<[PathBuf; 2]> {
    register_font();
    let png = dir.join(format!("{}.png", fig.name));
    let svg = dir.join(format!("{}.svg", fig.name));
    let err = |e: Box<dyn std::error::Error>| std::io::Error::other(format!("{}: {e}", fig.name));
    // drawn to temporaries, then renamed: a figure is never left half-written
    let tmp_png = dir.join(format!(".{}.tmp.png", fig.name));
    draw(
        BitMapBackend::new(&tmp_png, (1000, 650)).into_drawing_area(),
        fig,
    )
    .map_err(err)?;
    std::fs::rename(&tmp_png, &png)?;
    let mut text = String::new();
    draw(
        SVGBackend::with_string(&mut text, (1000, 650)).into_drawing_area(),
        fig,
    )
    .map_err(err)?;
    dusty_core::output::write_atomic(&svg, text.as_bytes())?;
    Ok([png, svg])
}

/// A CSV file as (header, rows of fields); quoted fields unquoted.
fn read_csv(path: &Path) -> Option<(Vec<String>, Vec<Vec<String>>)> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let head = split(lines.next()?);
    Some((head, lines.filter(|l| !l.is_empty()).map(split).collect()))
}

fn split(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Column `name` of a CSV file as numbers (None if the file, the column or a number is
/// missing).
pub(crate) fn numbers(path: &Path, name: &str) -> Option<Vec<f64>> {
    let (head, rows) = read_csv(path)?;
    let k = head.iter().position(|h| h == name)?;
    rows.iter()
        .map(|r| r.get(k).and_then(|x| x.parse().ok()))
        .collect()
}

/// The figures of one run or several (label, run folder): see the module docs.
fn run_figures(runs: &[(String, PathBuf)], out: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let mut push = |fig: Figure| -> std::io::Result<()> {
        if fig.series.iter().any(|s| !s.points.is_empty()) {
            written.extend(save(&fig, out)?);
        }
        Ok(())
    };
    let fig = |name: &str, title: &str, x: &str, y: &str| Figure {
        name: name.into(),
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        log_x: false,
        log_y: false,
        series: Vec::new(),
        y_names: Vec::new(),
    };
    let curves = |file: &str, xs: &dyn Fn(&Path) -> Option<Vec<f64>>, col: &str| -> Vec<Series> {
        runs.iter()
            .filter_map(|(label, dir)| {
                let p = dir.join(file);
                let x = xs(&p)?;
                let y = numbers(&p, col)?;
                Some(Series {
                    label: label.clone(),
                    points: x.into_iter().zip(y).collect(),
                    kind: Kind::Line,
                })
            })
            .collect()
    };
    let mid = |lo: &'static str, hi: &'static str| {
        move |p: &Path| -> Option<Vec<f64>> {
            let a = numbers(p, lo)?;
            let b = numbers(p, hi)?;
            Some(a.iter().zip(&b).map(|(a, b)| 0.5 * (a + b)).collect())
        }
    };
    let mut f = fig(
        "angles",
        "Collision angles (relative velocity to line of centres)",
        "angle (deg)",
        "fraction of pair collisions",
    );
    f.series = curves(
        "collision_angles.csv",
        &mid("angle_lo_deg", "angle_hi_deg"),
        "fraction",
    );
    push(f)?;
    let mut f = fig(
        "dissipation",
        "Energy dissipated in collisions",
        "time (s)",
        "dissipated (J)",
    );
    f.series = curves("energy.csv", &|p| numbers(p, "time"), "dissipated");
    push(f)?;
    for (col, title, y) in [
        ("intensity", "Impact intensity", "intensity / (n V_inf)"),
        (
            "normal_velocity",
            "Mean normal impact velocity",
            "v_n / V_inf",
        ),
        (
            "energy_flux",
            "Energy flux to the surface",
            "q / (rho_p V_inf^3 / 2)",
        ),
    ] {
        let mut f = fig(
            &format!("surface_{col}"),
            title,
            "polar angle from the stagnation point (deg)",
            y,
        );
        f.series = curves("surface.csv", &mid("theta_lo_deg", "theta_hi_deg"), col);
        push(f)?;
    }
    // collisions near and away from the surface, one position per run
    let mut near = Vec::new();
    let mut away = Vec::new();
    let mut names = Vec::new();
    for (label, dir) in runs {
        let s: Option<serde_json::Value> = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let get = |k: &str| s.as_ref().and_then(|s| s.get(k)).and_then(|v| v.as_f64());
        if let (Some(n), Some(a)) = (
            get("collisions_near_surface_real"),
            get("collisions_away_real"),
        ) {
            let y = names.len() as f64;
            near.push((n, y));
            away.push((a, y));
            names.push(label.clone());
        }
    }
    if !names.is_empty() {
        let mut f = fig(
            "collisions_near_away",
            "Pair collisions near (d <= 0.02 R) and away from the surface",
            "real pair collisions",
            "",
        );
        f.log_x = true;
        f.y_names = names;
        f.series = vec![
            Series {
                label: "near the surface".into(),
                points: near,
                kind: Kind::Markers,
            },
            Series {
                label: "away".into(),
                points: away,
                kind: Kind::Markers,
            },
        ];
        push(f)?;
    }
    Ok(written)
}

/// A sweep's rows grouped by (method, parameters): mean wall time, mean of each column,
/// probe factor, first run folder.
struct Group {
    method: String,
    parameters: String,
    wall: f64,
    errors: BTreeMap<String, f64>,
    factor: Option<f64>,
    first_dir: Option<PathBuf>,
}

/// The runs of `sweep.csv` in `dir` grouped by method and parameters (means over seeds),
/// the error metrics (`err_*` columns), and the noise floor of each metric.
#[allow(clippy::type_complexity)]
fn read_groups(dir: &Path) -> std::io::Result<(Vec<Group>, Vec<String>, BTreeMap<String, f64>)> {
    let (head, rows) = read_csv(&dir.join("sweep.csv")).ok_or_else(|| {
        std::io::Error::other(format!("cannot read {}", dir.join("sweep.csv").display()))
    })?;
    let col = |name: &str| head.iter().position(|h| h == name);
    let get =
        |r: &[String], name: &str| -> Option<String> { col(name).and_then(|k| r.get(k).cloned()) };
    let val = |r: &[String], name: &str| get(r, name).and_then(|x| x.parse::<f64>().ok());
    let metrics: Vec<String> = head
        .iter()
        .filter(|h| h.starts_with("err_"))
        .cloned()
        .collect();
    let run_dirs: Vec<PathBuf> = {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("runs"))
            .map(|it| it.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        v.sort();
        v
    };
    let mut groups: Vec<Group> = Vec::new();
    let mut counts: Vec<usize> = Vec::new();
    let mut floor: BTreeMap<String, f64> = BTreeMap::new();
    for (i, r) in rows.iter().enumerate() {
        let role = get(r, "role").unwrap_or_default();
        if role == "noise_floor" {
            for m in &metrics {
                if let Some(v) = val(r, m) {
                    floor.insert(m.clone(), v);
                }
            }
            continue;
        }
        let method = get(r, "method").unwrap_or_default();
        let parameters = get(r, "parameters").unwrap_or_default();
        let prefix = format!("{i:03}_");
        let run_dir = run_dirs
            .iter()
            .find(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with(&prefix))
            })
            .cloned();
        let k = match groups
            .iter()
            .position(|g| g.method == method && g.parameters == parameters)
        {
            Some(k) => k,
            None => {
                let factor = parameters
                    .split(' ')
                    .find_map(|p| p.strip_prefix("factor="))
                    .and_then(|f| f.parse().ok());
                groups.push(Group {
                    method: method.clone(),
                    parameters: parameters.clone(),
                    wall: 0.0,
                    errors: BTreeMap::new(),
                    factor,
                    first_dir: run_dir,
                });
                counts.push(0);
                groups.len() - 1
            }
        };
        counts[k] += 1;
        let g = &mut groups[k];
        g.wall += val(r, "wall_s").unwrap_or(f64::NAN);
        for m in &metrics {
            *g.errors.entry(m.clone()).or_insert(0.0) += val(r, m).unwrap_or(f64::NAN);
        }
    }
    for (g, &n) in groups.iter_mut().zip(&counts) {
        g.wall /= n as f64;
        for v in g.errors.values_mut() {
            *v /= n as f64;
        }
    }
    Ok((groups, metrics, floor))
}

/// A line per label through its points, sorted along x.
fn lines(by_label: BTreeMap<String, Vec<(f64, f64)>>) -> Vec<Series> {
    by_label
        .into_iter()
        .map(|(label, mut points)| {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series {
                label,
                points,
                kind: Kind::Line,
            }
        })
        .collect()
}

/// The figure of the error in metric `m` against the run time: a line per method through
/// its groups (the mean over seeds of each set of parameters), the Pareto front, and the
/// noise floor of the reference seeds where the sweep has one.
fn error_figure(
    m: &str,
    groups: &[Group],
    floor: &BTreeMap<String, f64>,
    dir: &Path,
) -> std::io::Result<Vec<PathBuf>> {
    let pts: Vec<(usize, f64, f64)> = groups
        .iter()
        .enumerate()
        .filter_map(|(k, g)| {
            let e = g.errors.get(m).copied()?;
            (e.is_finite() && e > 0.0 && g.wall > 0.0).then_some((k, g.wall, e))
        })
        .collect();
    if pts.is_empty() {
        return Ok(Vec::new());
    }
    let mut by_method: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for &(k, t, e) in &pts {
        by_method
            .entry(groups[k].method.clone())
            .or_default()
            .push((t, e));
    }
    let mut series = lines(by_method);
    // Pareto front: sorted by time, each point more accurate than all faster ones
    let mut sorted: Vec<(f64, f64)> = pts.iter().map(|p| (p.1, p.2)).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for (t, e) in sorted {
        if e < best {
            best = e;
            front.push((t, e));
        }
    }
    series.push(Series {
        label: "Pareto front".into(),
        points: front,
        kind: Kind::Front,
    });
    if let Some(&fl) = floor.get(m) {
        let (t0, t1) = pts
            .iter()
            .fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        series.push(Series {
            label: "noise floor (reference seeds)".into(),
            points: vec![(t0, fl), (t1, fl)],
            kind: Kind::Floor,
        });
    }
    let what = m.trim_start_matches("err_").replace('_', " ");
    Ok(save(
        &Figure {
            name: format!("error_vs_time_{}", m.trim_start_matches("err_")),
            title: format!("Error in {what} against run time"),
            x_label: "wall time per run (s)".into(),
            y_label: format!("relative error in {what}"),
            log_x: true,
            log_y: true,
            series,
            y_names: Vec::new(),
        },
        dir,
    )?
    .to_vec())
}

/// The figure of the run time against the probe factor F: a line per method and set of
/// its other parameters, where the sweep varies F.
fn factor_figure(groups: &[Group], dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut by_method: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for g in groups {
        if let Some(f) = g.factor {
            // one curve per method and set of its other parameters
            let rest: Vec<&str> = g
                .parameters
                .split(' ')
                .filter(|p| !p.is_empty() && !p.starts_with("factor="))
                .collect();
            let label = if rest.is_empty() {
                g.method.clone()
            } else {
                format!("{} {}", g.method, rest.join(" "))
            };
            by_method.entry(label).or_default().push((f, g.wall));
        }
    }
    if !by_method.is_empty() {
        let series = lines(by_method);
        return Ok(save(
            &Figure {
                name: "time_vs_factor".into(),
                title: "Run time against the probe factor F".into(),
                x_label: "F (real particles per computational one)".into(),
                y_label: "wall time per run (s)".into(),
                log_x: true,
                log_y: true,
                series,
                y_names: Vec::new(),
            },
            dir,
        )?
        .to_vec());
    }
    Ok(Vec::new())
}

fn sweep_figures(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let (groups, metrics, floor) = read_groups(dir)?;
    let mut written = Vec::new();
    for m in &metrics {
        written.extend(error_figure(m, &groups, &floor, dir)?);
    }
    written.extend(factor_figure(&groups, dir)?);
    let runs: Vec<(String, PathBuf)> = groups
        .iter()
        .filter_map(|g| {
            let label = if g.parameters.is_empty() {
                g.method.clone()
            } else {
                format!("{} {}", g.method, g.parameters)
            };
            g.first_dir.clone().map(|d| (label, d))
        })
        .collect();
    written.extend(run_figures(&runs, dir)?);
    Ok(written)
}

/// Draws every figure of the run or sweep folder `dir` into it; the files written.
pub fn plot(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    if dir.join("sweep.csv").is_file() {
        sweep_figures(dir)
    } else if dir.join("summary.json").is_file() {
        let label = dir
            .file_name()
            .map_or("run".into(), |n| n.to_string_lossy().into_owned());
        run_figures(&[(label, dir.to_path_buf())], dir)
    } else {
        Err(std::io::Error::other(format!(
            "{} holds neither sweep.csv nor a run's summary.json",
            dir.display()
        )))
    }
}
