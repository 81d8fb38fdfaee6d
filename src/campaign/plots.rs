//! The campaign's plots: a heat map per metric over V x sigma (worst over maneuvers and plants
//! at each point, a colour bar, the cells beyond the bound framed in red) and a histogram per
//! metric over the Monte Carlo flights (the bound marked).

use super::{Campaign, METRICS, TableData};
use crate::error::PathError;
use crate::plot::{PlotError, font_available, padded_range, tick_format};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Viridis at five stops, linearly interpolated.
fn colour(u: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let x = u * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let m = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// How a metric's values are shown: relative metrics in percent, times in seconds.
fn display(metric: &str) -> (f64, &'static str) {
    match METRICS.iter().find(|m| m.0 == metric).map(|m| m.1) {
        Some("s") => (1.0, "s"),
        _ => (100.0, "%"),
    }
}

/// One cell of a heat map.
#[derive(Debug, Clone, Copy)]
enum Cell {
    /// No flight at this (V, sigma).
    Empty,
    /// No flight here was flown (all failed to start or failed).
    Failed,
    /// The worst value (infinite: a rise time never reached), and whether any flight here is
    /// beyond the bound.
    Value(f64, bool),
}

fn sorted_unique(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Heat map of `metric` over V x sigma into `path`.
pub fn heatmap(c: &Campaign, t: &TableData, metric: &str, path: &Path) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let col = |n: &str| {
        t.col(n).ok_or_else(|| PlotError::MissingColumn {
            column: n.to_string(),
        })
    };
    let (cv, cs, cm, cst, cvi) = (
        col("V")?,
        col("sigma")?,
        col(metric)?,
        col("status")?,
        col("violations")?,
    );
    let vs = sorted_unique((0..t.rows.len()).filter_map(|r| t.num(r, cv)).collect());
    let ss = sorted_unique((0..t.rows.len()).filter_map(|r| t.num(r, cs)).collect());
    if vs.is_empty() || ss.is_empty() {
        return Err(PlotError::NoPoints {
            path: path.to_path_buf(),
        });
    }
    let mut cells = vec![vec![Cell::Empty; ss.len()]; vs.len()];
    for (r, row) in t.rows.iter().enumerate() {
        let (Some(v), Some(s)) = (t.num(r, cv), t.num(r, cs)) else {
            continue;
        };
        let i = vs.iter().position(|x| *x == v).unwrap_or(0);
        let j = ss.iter().position(|x| *x == s).unwrap_or(0);
        let flown = row[cst] == "ok" || row[cst] == "discarded";
        let over = row[cvi].split(';').any(|x| x == metric);
        let x = t.num(r, cm).unwrap_or(f64::INFINITY);
        cells[i][j] = match (cells[i][j], flown) {
            (Cell::Empty | Cell::Failed, false) => Cell::Failed,
            (Cell::Empty | Cell::Failed, true) => Cell::Value(x, over),
            (Cell::Value(a, o), false) => Cell::Value(a, o),
            (Cell::Value(a, o), true) => Cell::Value(a.max(x), o || over),
        };
    }
    let (scale, unit) = display(metric);
    let finite: Vec<f64> = cells
        .iter()
        .flatten()
        .filter_map(|c| match c {
            Cell::Value(x, _) if x.is_finite() => Some(x * scale),
            _ => None,
        })
        .collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    let (lo, mut hi) = if lo.is_finite() {
        (
            lo.min(0.0),
            if hi > lo.min(0.0) {
                hi
            } else {
                lo.min(0.0) + 1.0
            },
        )
    } else {
        (0.0, 1.0)
    };
    // With a bound, the colours resolve 0 to 10 times the bound; larger values saturate (their
    // numbers are printed in the cells), so one wild point does not flatten the rest.
    let top_bound = c
        .file
        .bounds
        .lines(metric)
        .iter()
        .fold(0.0f64, |m, b| m.max(*b))
        * scale;
    let clipped = top_bound > 0.0 && hi > 10.0 * top_bound;
    if clipped {
        hi = 10.0 * top_bound;
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(PathError::at(path))?;
    }
    let text = font_available();
    let root = BitMapBackend::new(path, (1000, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let bounds: Vec<f64> = c
        .file
        .bounds
        .lines(metric)
        .iter()
        .map(|b| b * scale)
        .collect();
    let title = format!(
        "{}: {metric} [{unit}], worst over maneuvers{} at each point{}",
        c.name,
        if c.plants.len() > 1 {
            " and plants"
        } else {
            ""
        },
        match c.file.bounds.text(metric) {
            Some(b) if scale == 1.0 => format!("; bound {b} {unit}: red frame = beyond it"),
            Some(_) => format!(
                "; bound {} {unit}: red frame = beyond it",
                bounds
                    .iter()
                    .map(|b| fmt_value(*b))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => String::new(),
        }
    );
    let root = if text {
        root.titled(&title, ("sans-serif", 18))
            .map_err(|e| err(&e))?
    } else {
        root
    };
    let (left, right) = root.split_horizontally(840);
    let (nx, ny) = (vs.len(), ss.len());
    let mut b = ChartBuilder::on(&left);
    b.margin(10);
    if text {
        b.x_label_area_size(40).y_label_area_size(70);
    }
    let mut chart = b
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
        .map_err(|e| err(&e))?;
    if text {
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .x_desc("V [m/s]")
            .y_desc("sigma [-]")
            .axis_desc_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        // Tick labels at the cell centres, drawn on the area beside the plot (plotters places
        // its own ticks at round numbers).
        let base = left.get_base_pixel();
        let label = ("sans-serif", 13).into_font();
        for (i, v) in vs.iter().enumerate() {
            let p = chart.backend_coord(&(i as f64 + 0.5, 0.0));
            let style = label
                .clone()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top));
            left.draw_text(&v.to_string(), &style, (p.0 - base.0, p.1 - base.1 + 6))
                .map_err(|e| err(&e))?;
        }
        for (j, sg) in ss.iter().enumerate() {
            let p = chart.backend_coord(&(0.0, j as f64 + 0.5));
            let style = label
                .clone()
                .color(&BLACK)
                .pos(Pos::new(HPos::Right, VPos::Center));
            left.draw_text(&sg.to_string(), &style, (p.0 - base.0 - 6, p.1 - base.1))
                .map_err(|e| err(&e))?;
        }
    }
    let cell_font = if nx * ny > 80 { 11 } else { 14 };
    for (i, column) in cells.iter().enumerate() {
        for (j, cell) in column.iter().enumerate() {
            let (x, y) = (i as f64, j as f64);
            let corners = [(x, y), (x + 1.0, y + 1.0)];
            let (fill, label, over) = match *cell {
                Cell::Empty => continue,
                Cell::Failed => (RGBColor(170, 170, 170), "failed".to_string(), true),
                Cell::Value(x, over) => {
                    let u = (x * scale - lo) / (hi - lo);
                    let label = if x.is_finite() {
                        fmt_value(x * scale)
                    } else {
                        "n/r".to_string()
                    };
                    (colour(u), label, over)
                }
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(corners, fill.filled())))
                .map_err(|e| err(&e))?;
            let p0 = chart.plotting_area().map_coordinate(&corners[0]);
            let p1 = chart.plotting_area().map_coordinate(&corners[1]);
            let (w, h) = ((p1.0 - p0.0).abs(), (p0.1 - p1.1).abs());
            let top_left = (x, y + 1.0);
            if over {
                // A red frame just inside the cell.
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(top_left)
                            + Rectangle::new(
                                [(3, 3), (w - 3, h - 3)],
                                RGBColor(220, 20, 20).stroke_width(3),
                            ),
                    ))
                    .map_err(|e| err(&e))?;
            }
            if text {
                let lum = 0.299 * fill.0 as f64 + 0.587 * fill.1 as f64 + 0.114 * fill.2 as f64;
                let ink = if lum > 140.0 { BLACK } else { WHITE };
                let style = ("sans-serif", cell_font)
                    .into_font()
                    .color(&ink)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(top_left) + Text::new(label, (w / 2, h / 2), style),
                    ))
                    .map_err(|e| err(&e))?;
            }
        }
    }
    colour_bar(&right, path, lo, hi, &bounds, unit, clipped, text)?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

fn fmt_value(x: f64) -> String {
    if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else if x.abs() >= 1.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

/// The colour bar of the heat map at `path`.
#[allow(clippy::too_many_arguments)]
fn colour_bar(
    area: &DrawingArea<BitMapBackend, Shift>,
    path: &Path,
    lo: f64,
    hi: f64,
    bounds: &[f64],
    unit: &str,
    clipped: bool,
    text: bool,
) -> Result<(), PlotError> {
    let e = |x: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_path_buf(),
        message: x.to_string(),
    };
    let mut b = ChartBuilder::on(area);
    b.margin_top(20)
        .margin_bottom(50)
        .margin_left(10)
        .margin_right(20);
    if text {
        b.y_label_area_size(70);
    }
    let mut chart = b.build_cartesian_2d(0.0..1.0, lo..hi).map_err(|x| e(&x))?;
    let n = 200;
    chart
        .draw_series((0..n).map(|k| {
            let (a, z) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            Rectangle::new(
                [(0.0, lo + (hi - lo) * a), (1.0, lo + (hi - lo) * z)],
                colour((a + z) / 2.0).filled(),
            )
        }))
        .map_err(|x| e(&x))?;
    let shown: Vec<f64> = bounds
        .iter()
        .copied()
        .filter(|b| *b >= lo && *b <= hi)
        .collect();
    for bd in shown.iter().copied() {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, bd), (1.0, bd)],
                RGBColor(220, 20, 20).stroke_width(3),
            )))
            .map_err(|x| e(&x))?;
    }
    if text {
        let f = tick_format(lo, hi);
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(crate::plot::TICKS)
            .y_label_formatter(&|v| f(*v))
            .y_desc(format!(
                "[{unit}]{}{}",
                if !shown.is_empty() {
                    ", red line: bound"
                } else {
                    ""
                },
                if clipped {
                    ", top colour: this or more"
                } else {
                    ""
                }
            ))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// Histogram of `metric` over the flown flights of the table into `path`, the bound marked.
pub fn histogram(c: &Campaign, t: &TableData, metric: &str, path: &Path) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let col = |n: &str| {
        t.col(n).ok_or_else(|| PlotError::MissingColumn {
            column: n.to_string(),
        })
    };
    let (cm, cst) = (col(metric)?, col("status")?);
    let (scale, unit) = display(metric);
    let mut values = Vec::new();
    let mut not_reached = 0;
    let mut not_flown = 0;
    for (r, row) in t.rows.iter().enumerate() {
        if row[cst] != "ok" && row[cst] != "discarded" {
            not_flown += 1;
            continue;
        }
        match t.num(r, cm) {
            Some(x) => values.push(x * scale),
            None => not_reached += 1,
        }
    }
    let bounds: Vec<f64> = c
        .file
        .bounds
        .lines(metric)
        .iter()
        .map(|b| b * scale)
        .collect();
    let (mut lo, mut hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    for &b in &bounds {
        lo = lo.min(b);
        hi = hi.max(b);
    }
    // As the heat maps: with a bound the axis ends at 10 times it, so a long tail does not squash
    // the bins near the bound; the flights beyond are counted in the title.
    let top_bound = bounds.iter().fold(0.0f64, |m, b| m.max(*b));
    let cut = top_bound > 0.0 && hi > 10.0 * top_bound;
    if cut {
        hi = 10.0 * top_bound;
    }
    let (lo, hi) = padded_range(lo, hi);
    let bins = 40;
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    let mut beyond = 0;
    for x in &values {
        if *x > hi {
            beyond += 1;
            continue;
        }
        let k = (((x - lo) / width).floor() as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(PathError::at(path))?;
    }
    let text = font_available();
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut extra = Vec::new();
    if not_reached > 0 {
        extra.push(format!("{not_reached} never reached 90 %"));
    }
    if not_flown > 0 {
        extra.push(format!("{not_flown} not flown"));
    }
    if beyond > 0 {
        extra.push(format!(
            "{beyond} beyond {} {unit}, not shown",
            fmt_value(hi)
        ));
    }
    let title = format!(
        "{}: {metric} [{unit}] over {} flights{}{}",
        c.name,
        values.len(),
        if extra.is_empty() {
            String::new()
        } else {
            format!(" ({})", extra.join(", "))
        },
        if bounds.is_empty() {
            String::new()
        } else {
            format!(
                "; red line: bound {}",
                bounds
                    .iter()
                    .map(|b| fmt_value(*b))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let root = if text {
        root.titled(&title, ("sans-serif", 18))
            .map_err(|e| err(&e))?
    } else {
        root
    };
    let mut b = ChartBuilder::on(&root);
    b.margin(12);
    if text {
        b.x_label_area_size(40).y_label_area_size(60);
    }
    let mut chart = b
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(|e| err(&e))?;
    if text {
        let f = tick_format(lo, hi);
        chart
            .configure_mesh()
            .x_labels(crate::plot::TICKS)
            .x_label_formatter(&|v| f(*v))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .x_desc(format!("{metric} [{unit}]"))
            .y_desc("flights")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| err(&e))?;
    }
    chart
        .draw_series(
            counts
                .iter()
                .enumerate()
                .filter(|(_, n)| **n > 0)
                .map(|(k, n)| {
                    let x0 = lo + k as f64 * width;
                    Rectangle::new(
                        [(x0, 0.0), (x0 + width, *n as f64)],
                        RGBColor(31, 119, 180).filled(),
                    )
                }),
        )
        .map_err(|e| err(&e))?;
    for &bd in &bounds {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(bd, 0.0), (bd, top)],
                RGBColor(220, 20, 20).stroke_width(3),
            )))
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
