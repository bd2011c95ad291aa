//! Draws a [`Figure`] with plotters onto a PNG (bitmap) or SVG backend.
//!
//! Text uses DejaVu Sans embedded in the binary (assets/fonts, Bitstream Vera licence) through
//! plotters' pure-Rust `ab_glyph` path, so plotting needs no system fonts.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::figures::{CurveStyle, Figure, HEADER_HEIGHT_PX, Panel};

static FONT_TTF: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FONT: &str = "sans-serif";

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("the embedded font assets/fonts/DejaVuSans.ttf could not be parsed")]
    Font,
    /// plotters' error, whose type depends on the backend: kept as its text.
    #[error("{0}")]
    Backend(String),
}

/// Registers the embedded font once; an error means the embedded file is not a font.
fn ensure_font() -> Result<(), RenderError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_TTF).is_ok());
    if ok { Ok(()) } else { Err(RenderError::Font) }
}

const SETTLED_COLOUR: RGBColor = RGBColor(31, 119, 180);
const PROVISIONAL_COLOUR: RGBColor = RGBColor(230, 110, 0);
const INPUT_COLOUR: RGBColor = RGBColor(44, 160, 44);
const KNOT_COLOUR: RGBColor = RGBColor(120, 120, 120);
const TOTAL_COLOUR: RGBColor = RGBColor(20, 20, 20);
const LINK_PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// More points than this are drawn as a line only: markers would merge into a smear.
const MAX_MARKERS: usize = 400;

/// Writes `figure` as a PNG file.
pub fn write_png(figure: &Figure, path: &Path) -> Result<(), RenderError> {
    ensure_font()?;
    let root = BitMapBackend::new(path, figure.size_px()).into_drawing_area();
    draw(figure, &root)?;
    root.present()
        .map_err(|e| RenderError::Backend(e.to_string()))
}

/// Writes `figure` as an SVG file.
pub fn write_svg(figure: &Figure, path: &Path) -> Result<(), RenderError> {
    ensure_font()?;
    let root = SVGBackend::new(path, figure.size_px()).into_drawing_area();
    draw(figure, &root)?;
    root.present()
        .map_err(|e| RenderError::Backend(e.to_string()))
}

fn draw<DB: DrawingBackend>(
    figure: &Figure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), RenderError> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| RenderError::Backend(e.to_string());
    root.fill(&WHITE).map_err(err)?;
    let (header, body) = root.split_vertically(HEADER_HEIGHT_PX);
    draw_header(figure, &header).map_err(err)?;
    let areas = body.split_evenly((figure.rows.max(1), figure.cols.max(1)));
    for (panel, area) in figure.panels.iter().zip(&areas) {
        draw_panel(panel, figure.x_end_s, area).map_err(err)?;
    }
    Ok(())
}

fn draw_header<DB: DrawingBackend>(
    figure: &Figure,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.draw_text(
        &figure.title,
        &(FONT, 20).into_font().color(&BLACK),
        (12, 8),
    )?;
    let (width, _) = area.dim_in_pixel();
    let subtitle_style = (FONT, 13).into_font().color(&RGBColor(90, 90, 90));
    let subtitle_width = area
        .estimate_text_size(&figure.subtitle, &subtitle_style)
        .map_or(200, |(w, _)| w as i32);
    area.draw_text(
        &figure.subtitle,
        &subtitle_style,
        (width as i32 - subtitle_width - 12, 12),
    )?;
    let text_style = (FONT, 14).into_font().color(&BLACK);
    let mut x = 16;
    let y = 48;
    let mut entries: Vec<(Option<CurveStyle>, &str)> = figure
        .legend
        .iter()
        .map(|s| (Some(*s), s.legend_text()))
        .collect();
    if figure.panels.iter().any(|p| !p.knots_s.is_empty()) {
        entries.push((None, "knots (input sample times)"));
    }
    for (style, text) in entries {
        match style {
            Some(style) => draw_legend_glyph(area, style, (x, y))?,
            None => area.draw(&PathElement::new(
                vec![(x + 14, y - 3), (x + 14, y + 7)],
                KNOT_COLOUR.stroke_width(2),
            ))?,
        }
        area.draw_text(text, &text_style, (x + 36, y - 7))?;
        let text_width = area
            .estimate_text_size(text, &text_style)
            .map_or(220, |(w, _)| w as i32);
        x += 36 + text_width + 28;
    }
    Ok(())
}

/// A 28-pixel sample of a curve style, centred vertically on `y`.
fn draw_legend_glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: CurveStyle,
    (x, y): (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let line = vec![(x, y + 2), (x + 28, y + 2)];
    match style {
        CurveStyle::Settled => area.draw(&PathElement::new(line, SETTLED_COLOUR.stroke_width(2))),
        CurveStyle::Provisional => {
            area.draw(&DashedPathElement::new(
                line,
                5,
                3,
                PROVISIONAL_COLOUR.stroke_width(1),
            ))?;
            area.draw(&Circle::new(
                (x + 14, y + 2),
                3,
                PROVISIONAL_COLOUR.stroke_width(1),
            ))
        }
        CurveStyle::Input => area.draw(&Cross::new(
            (x + 14, y + 2),
            4,
            INPUT_COLOUR.stroke_width(1),
        )),
        CurveStyle::Total => {
            area.draw(&PathElement::new(line, TOTAL_COLOUR.stroke_width(2)))?;
            area.draw(&Circle::new((x + 14, y + 2), 3, TOTAL_COLOUR.filled()))
        }
        CurveStyle::Link(i) => area.draw(&PathElement::new(
            line,
            LINK_PALETTE[i % LINK_PALETTE.len()].stroke_width(1),
        )),
    }
}

/// The value range of a panel's curves, padded by 6 %; a flat or empty panel gets a unit span.
fn y_range(panel: &Panel) -> (f64, f64) {
    let values = panel
        .curves
        .iter()
        .flat_map(|c| c.pieces.iter().flatten())
        .map(|&(_, v)| v)
        .filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let half = (0.1 * lo.abs()).max(1e-9);
        return (lo - half, hi + half);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// Tick text: plain decimals in a readable range, scientific notation outside it.
fn tick_label(value: f64) -> String {
    let magnitude = value.abs();
    if magnitude == 0.0 {
        "0".to_owned()
    } else if !(1e-3..1e5).contains(&magnitude) {
        format!("{value:.1e}")
    } else {
        let text = format!("{value:.4}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        text.to_owned()
    }
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    x_end_s: f64,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (y_lo, y_hi) = y_range(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.caption, (FONT, 15))
        .margin(6)
        .margin_right(16)
        .x_label_area_size(38)
        .y_label_area_size(72)
        .build_cartesian_2d(0.0..x_end_s, y_lo..y_hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(&panel.y_label)
        .x_labels(7)
        .y_labels(6)
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(220, 220, 220))
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()?;
    if y_lo < 0.0 && y_hi > 0.0 {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (x_end_s, 0.0)],
            RGBColor(170, 170, 170).stroke_width(1),
        )))?;
    }
    // Knots: short ticks rising from the bottom axis.
    let tick_top = y_lo + 0.05 * (y_hi - y_lo);
    chart.draw_series(
        panel.knots_s.iter().map(|&t| {
            PathElement::new(vec![(t, y_lo), (t, tick_top)], KNOT_COLOUR.stroke_width(1))
        }),
    )?;
    let mut labelled = false;
    for curve in &panel.curves {
        for piece in &curve.pieces {
            let markers = piece.len() <= MAX_MARKERS;
            match curve.style {
                CurveStyle::Settled => {
                    chart.draw_series(LineSeries::new(
                        piece.iter().copied(),
                        SETTLED_COLOUR.stroke_width(2),
                    ))?;
                }
                CurveStyle::Provisional => {
                    chart.draw_series(DashedLineSeries::new(
                        piece.iter().copied(),
                        5,
                        3,
                        PROVISIONAL_COLOUR.stroke_width(1),
                    ))?;
                    if markers {
                        chart.draw_series(
                            piece
                                .iter()
                                .map(|&p| Circle::new(p, 3, PROVISIONAL_COLOUR.stroke_width(1))),
                        )?;
                    }
                }
                CurveStyle::Input => {
                    chart.draw_series(
                        piece
                            .iter()
                            .map(|&p| Cross::new(p, 3, INPUT_COLOUR.stroke_width(1))),
                    )?;
                }
                CurveStyle::Total => {
                    let series = chart.draw_series(LineSeries::new(
                        piece.iter().copied(),
                        TOTAL_COLOUR.stroke_width(2),
                    ))?;
                    if let Some(label) = &curve.label {
                        series.label(label.as_str()).legend(|(x, y)| {
                            PathElement::new(
                                vec![(x, y), (x + 18, y)],
                                TOTAL_COLOUR.stroke_width(2),
                            )
                        });
                        labelled = true;
                    }
                    if markers {
                        chart.draw_series(
                            piece
                                .iter()
                                .map(|&p| Circle::new(p, 2, TOTAL_COLOUR.filled())),
                        )?;
                    }
                }
                CurveStyle::Link(i) => {
                    let colour = LINK_PALETTE[i % LINK_PALETTE.len()];
                    let series = chart.draw_series(LineSeries::new(
                        piece.iter().copied(),
                        colour.stroke_width(1),
                    ))?;
                    if let Some(label) = &curve.label {
                        series.label(label.as_str()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(1))
                        });
                        labelled = true;
                    }
                }
            }
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font((FONT, 11))
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_stay_short() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(1.5), "1.5");
        assert_eq!(tick_label(-0.25), "-0.25");
        assert_eq!(tick_label(120000.0), "1.2e5");
        assert_eq!(tick_label(0.00012), "1.2e-4");
    }
}
