//! PNG plots of result tables: stacked panels sharing the time axis.

use crate::error::PathError;
use crate::results::Table;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Why a plot was not drawn. Every message but [`PlotError::MissingColumn`]'s starts with
/// `plot <path>: `.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The table has no column of the x axis.
    #[error("plot {}: no {column} column", path.display())]
    NoColumn {
        /// The PNG file.
        path: PathBuf,
        /// The x axis column.
        column: String,
    },
    /// A campaign plot's table lacks a column it draws.
    #[error("the table has no column {column}")]
    MissingColumn {
        /// The column.
        column: String,
    },
    /// A campaign heat map's table has no (V, sigma) point.
    #[error("plot {}: no points", path.display())]
    NoPoints {
        /// The PNG file.
        path: PathBuf,
    },
    /// The table has fewer than two rows.
    #[error("plot {}: fewer than two samples", path.display())]
    TooFewSamples {
        /// The PNG file.
        path: PathBuf,
    },
    /// The directory of the file could not be created.
    #[error("plot {0}")]
    Io(#[from] PathError),
    /// The plotting backend failed (drawing or writing the PNG).
    #[error("plot {}: {message}", path.display())]
    Draw {
        /// The PNG file.
        path: PathBuf,
        /// What the backend said.
        message: String,
    },
}

/// One panel: a title and the columns drawn in it (with an optional display scale, e.g. rad to deg).
pub struct Panel<'a> {
    /// Panel title (with the unit).
    pub title: &'a str,
    /// Columns drawn in the panel.
    pub columns: &'a [&'a str],
    /// Factor applied to the values before drawing.
    pub scale: f64,
}

/// The layout of an FMU's result plot: the packager draws the FMU's reference result with these
/// panels into its `documentation/result.png`, and `hssv open-loop` draws its run with them. The
/// FMUs' panels are at the end of this file rather than beside their variable tables in
/// [`crate::fmus`], so that the adapters the FMU crates are built from do not name the plotting
/// side.
pub trait PlotPanels {
    /// The panels of the result plot.
    fn plot_panels() -> Vec<Panel<'static>>;
}

const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers a system sans-serif font once (plotters' ab_glyph backend draws text only with a
/// registered font). Returns whether one was found; without it the plot is drawn without text.
pub(crate) fn font_available() -> bool {
    static FOUND: OnceLock<bool> = OnceLock::new();
    *FOUND.get_or_init(|| {
        FONT_PATHS.iter().any(|p| {
            std::fs::read(p).is_ok_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
            })
        })
    })
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The number of tick labels asked of plotters per axis (it picks a 1, 2 or 5 times 10^k spacing
/// with at most this many labels).
pub const TICKS: usize = 10;

/// The drawn range of a signal spanning `[lo, hi]`: 8 % margins, and a span of at least 1e-3 of
/// the signal's magnitude (1 for a signal that is identically zero), so that a constant or
/// nearly constant signal (a speed held at 75 m/s, a planing force that stays 0) gets an axis
/// whose ticks differ, rather than ticks that all read `75.0` or `-0.0`.
pub fn padded_range(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return (-1.0, 1.0);
    }
    let magnitude = lo.abs().max(hi.abs());
    let min_span = if magnitude > 0.0 {
        magnitude * 1e-3
    } else {
        1.0
    };
    let span = (hi - lo).max(min_span);
    let mid = 0.5 * (lo + hi);
    (mid - 0.58 * span, mid + 0.58 * span)
}

/// A tick-label formatter for an axis over `[lo, hi]` with [`TICKS`] labels: as many decimals as
/// the tick spacing needs (plotters' spacing is a 1, 2 or 5 times 10^k of at least
/// `(hi - lo) / TICKS`), scientific notation for spacings below 1e-6, and never a negative zero.
pub fn tick_format(lo: f64, hi: f64) -> impl Fn(f64) -> String {
    // The smallest 1, 2 or 5 times 10^k at least (hi - lo) / TICKS: plotters' spacing is never
    // finer, and a 2 or 5 needs no more decimals than the 1 of its decade.
    let raw = ((hi - lo) / TICKS as f64).abs();
    let step = if raw > 0.0 && raw.is_finite() {
        let decade = 10f64.powf(raw.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * decade)
            .find(|s| *s >= raw * (1.0 - 1e-12))
            .unwrap_or(10.0 * decade)
    } else {
        1.0
    };
    let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
    // Significant digits of the scientific form: enough for the spacing at the axis' magnitude.
    let magnitude = lo.abs().max(hi.abs());
    let digits = ((magnitude / step).log10().ceil().max(1.0) as usize).min(12);
    move |v: f64| {
        // A tick at zero computed as a round-off residue (-6.6e-24) reads 0.
        let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
        if decimals > 6 {
            return if v == 0.0 {
                "0".to_string()
            } else {
                format!("{v:.digits$e}")
            };
        }
        let s = format!("{v:.decimals$}");
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

/// Draws `panels` of `table` against its `time` column into a PNG at `path`.
pub fn plot(table: &Table, title: &str, panels: &[Panel], path: &Path) -> Result<(), PlotError> {
    plot_against(table, "time", "time [s]", title, panels, path)
}

/// Draws `panels` of `table` against its column `x` (increasing; axis label `x_label`) into a PNG
/// at `path`.
pub fn plot_against(
    table: &Table,
    x: &str,
    x_label: &str,
    title: &str,
    panels: &[Panel],
    path: &Path,
) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let time = table.column(x).ok_or_else(|| PlotError::NoColumn {
        path: path.to_path_buf(),
        column: x.to_string(),
    })?;
    if time.len() < 2 {
        return Err(PlotError::TooFewSamples {
            path: path.to_path_buf(),
        });
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(PathError::at(path))?;
    }
    let text = font_available();
    let height = 40 + 260 * panels.len() as u32;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = if text {
        root.titled(title, ("sans-serif", 22))
            .map_err(|e| err(&e))?
    } else {
        root
    };
    let areas = root.split_evenly((panels.len(), 1));
    let (t0, t1) = (time[0], *time.last().unwrap_or(&time[0]));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let series: Vec<(&str, Vec<f64>)> = panel
            .columns
            .iter()
            .filter_map(|c| {
                table
                    .column(c)
                    .map(|v| (*c, v.iter().map(|x| x * panel.scale).collect()))
            })
            .collect();
        let (mut lo, mut hi) = series
            .iter()
            .flat_map(|(_, v)| v.iter())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        if !lo.is_finite() || !hi.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        let (y0, y1) = padded_range(lo, hi);
        let mut builder = ChartBuilder::on(area);
        builder.margin(8);
        if text {
            builder
                .caption(panel.title, ("sans-serif", 16))
                .x_label_area_size(30)
                .y_label_area_size(70);
        }
        let mut chart = builder
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| err(&e))?;
        if text {
            let (fx, fy) = (tick_format(t0, t1), tick_format(y0, y1));
            chart
                .configure_mesh()
                .x_labels(TICKS)
                .y_labels(TICKS)
                .x_label_formatter(&|v| fx(*v))
                .y_label_formatter(&|v| fy(*v))
                .x_desc(x_label)
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| err(&e))?;
        }
        for (k, (name, values)) in series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let s = chart
                .draw_series(LineSeries::new(
                    time.iter().copied().zip(values.iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
            if text {
                s.label(*name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

// The result plots of the shipped FMUs (docs/interfaces.md 2).

impl PlotPanels for crate::fmus::longitudinal::HssvLongitudinal {
    fn plot_panels() -> Vec<Panel<'static>> {
        vec![
            Panel {
                title: "depth of the nose z [m]",
                columns: &["z"],
                scale: 1.0,
            },
            Panel {
                title: "pitch angle theta and angle of attack alpha [deg]",
                columns: &["theta", "alpha"],
                scale: 180.0 / std::f64::consts::PI,
            },
            Panel {
                title: "pitch rate q [deg/s]",
                columns: &["q"],
                scale: 180.0 / std::f64::consts::PI,
            },
            Panel {
                title: "planing force at the transom [N, body z]",
                columns: &["planing_force"],
                scale: 1.0,
            },
            Panel {
                title: "immersion of the transom [m]",
                columns: &["immersion"],
                scale: 1.0,
            },
        ]
    }
}

impl PlotPanels for crate::fmus::plant::HssvPlant {
    fn plot_panels() -> Vec<Panel<'static>> {
        let deg = 180.0 / std::f64::consts::PI;
        vec![
            Panel {
                title: "body rates p, q, r [deg/s]",
                columns: &["p", "q", "r"],
                scale: deg,
            },
            Panel {
                title: "attitude phi, theta, psi [deg]",
                columns: &["phi", "theta", "psi"],
                scale: deg,
            },
            Panel {
                title: "body velocities v, w [m/s]",
                columns: &["v", "w"],
                scale: 1.0,
            },
            Panel {
                title: "speed V [m/s]",
                columns: &["V"],
                scale: 1.0,
            },
            Panel {
                title: "fin immersion [-]",
                columns: &[
                    "fin_immersion1",
                    "fin_immersion2",
                    "fin_immersion3",
                    "fin_immersion4",
                ],
                scale: 1.0,
            },
        ]
    }
}

impl PlotPanels for crate::fmus::controller::HssvLpvController {
    fn plot_panels() -> Vec<Panel<'static>> {
        let deg = 180.0 / std::f64::consts::PI;
        vec![
            Panel {
                title: "cavitator commands [deg]",
                columns: &["delta_c_pitch", "delta_c_yaw"],
                scale: deg,
            },
            Panel {
                title: "fin commands [deg]",
                columns: &["delta_f1", "delta_f2", "delta_f3", "delta_f4"],
                scale: deg,
            },
        ]
    }
}

impl PlotPanels for crate::fmus::maneuver::HssvManeuver {
    fn plot_panels() -> Vec<Panel<'static>> {
        let deg = 180.0 / std::f64::consts::PI;
        vec![
            Panel {
                title: "rate references [deg/s]",
                columns: &crate::lpv::data::REFERENCE_INPUTS,
                scale: deg,
            },
            Panel {
                title: "thrust [N]",
                columns: &["thrust"],
                scale: 1.0,
            },
            Panel {
                title: "cavitation number [-]",
                columns: &["sigma"],
                scale: 1.0,
            },
        ]
    }
}
