//! `goalfilter markers --scene S --out DIR`: a printable PNG for every marker of a scene. Each
//! is the tag (its white margin included) with a line under it that says its family, id, size
//! and object. The PNG records its own density, chosen so that the black square prints at the
//! marker's `size_m` exactly when printed at 100 % (near `--dpi`, whole pixels a cell).

use std::path::{Path, PathBuf};

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use anyhow::{Context, Result, bail};
use clap::Args;
use goalfilter_perception::family::{BLACK_CELLS, Family};
use goalfilter_perception::image::GrayImage;

use crate::scene_cmd::load_scene;

const METRES_PER_INCH: f64 = 0.0254;

#[derive(Debug, Args)]
pub(crate) struct MarkersArgs {
    /// The scene: a built-in scene's name or a scene file; its objects' markers are drawn.
    #[arg(long)]
    scene: String,
    /// The folder to write the PNGs into (made if missing).
    #[arg(long)]
    out: PathBuf,
    /// About how many dots an inch the printer prints (each tag's cells are whole pixels, so a
    /// file's own density is near this, not exactly it).
    #[arg(long, default_value_t = 300)]
    dpi: u32,
}

pub(crate) fn run(args: &MarkersArgs) -> Result<()> {
    if !(72..=2400).contains(&args.dpi) {
        bail!("--dpi {}: expected 72 to 2400", args.dpi);
    }
    let scene = load_scene(&args.scene)?;
    let markers: Vec<_> = scene
        .objects
        .iter()
        .flat_map(|o| o.markers.iter().map(move |m| (o, m)))
        .collect();
    if markers.is_empty() {
        bail!(
            "{}: no object has markers; add [[objects.markers]] tables (id, size_m, \
             object_from_marker) to its scene file",
            args.scene
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot make {}", args.out.display()))?;
    let family = Family::tag36h11()?;
    let font = FontRef::try_from_slice(goalfilter_eval::plots::FONT).context("the label font")?;
    for (object, marker) in markers {
        let px_per_cell = cell_px(marker.size_m, args.dpi);
        let tag = family
            .tag_image(marker.id.0, px_per_cell)
            .with_context(|| {
                format!(
                    "marker {} at {} dpi is too large to draw",
                    marker.id, args.dpi
                )
            })?;
        let part = if marker.moving { " (moving part)" } else { "" };
        let label = format!(
            "tag36h11 id {}   {:.1} mm   {}{part}",
            marker.id,
            marker.size_m * 1000.0,
            object.id
        );
        let sheet = with_label(&tag, &label, &font, f64::from(args.dpi));
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // a few thousand
        let pixels_per_metre =
            (f64::from(px_per_cell) * BLACK_CELLS as f64 / marker.size_m).round() as u32;
        let path = args.out.join(format!("{}_{}.png", object.id, marker.id));
        sheet.write_png_at(&path, Some(pixels_per_metre))?;
        println!(
            "{}  id {:>3}  {:>5.1} mm  {}{part}  ({:.0} dpi)",
            display(&path),
            marker.id,
            marker.size_m * 1000.0,
            object.id,
            f64::from(pixels_per_metre) * METRES_PER_INCH
        );
    }
    Ok(())
}

fn display(path: &Path) -> String {
    path.display().to_string()
}

/// Whole pixels a cell so that 8 cells are `size_m` at about `dpi`.
fn cell_px(size_m: f64, dpi: u32) -> u32 {
    #[allow(
        clippy::cast_precision_loss,
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss
    )]
    let px = (size_m / METRES_PER_INCH * f64::from(dpi) / BLACK_CELLS as f64).round() as u32;
    px.max(1)
}

/// The tag centred over a white band holding `label` in 9-point text.
fn with_label(tag: &GrayImage, label: &str, font: &FontRef<'_>, dpi: f64) -> GrayImage {
    #[allow(clippy::cast_possible_truncation)]
    let text_px = (dpi * 9.0 / 72.0) as f32;
    let scaled = font.as_scaled(PxScale::from(text_px));
    let mut advance = 0.0f32;
    let mut previous = None;
    let mut placed = Vec::with_capacity(label.len());
    for c in label.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            advance += scaled.kern(p, id);
        }
        placed.push((id, advance));
        advance += scaled.h_advance(id);
        previous = Some(id);
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let (text_w, band_h) = (advance.ceil() as u32, (text_px * 2.0).ceil() as u32);
    let pad = band_h / 2;
    let width = tag.width_px.max(text_w + 2 * pad);
    let height = tag.height_px + band_h;
    let mut sheet = GrayImage::new(width, height);
    sheet.pixels.fill(255);
    let left = (width - tag.width_px) / 2;
    for y in 0..tag.height_px {
        let from = (y * tag.width_px) as usize;
        let to = (y * width + left) as usize;
        sheet.pixels[to..to + tag.width_px as usize]
            .copy_from_slice(&tag.pixels[from..from + tag.width_px as usize]);
    }
    #[allow(clippy::cast_precision_loss)]
    let x0 = ((width - text_w) / 2) as f32;
    #[allow(clippy::cast_precision_loss)]
    let baseline = tag.height_px as f32 + text_px * 1.25;
    for (id, x) in placed {
        let glyph = id.with_scale_and_position(text_px, point(x0 + x, baseline));
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            #[allow(clippy::cast_possible_truncation)]
            let (px, py) = (
                bounds.min.x as i64 + i64::from(gx),
                bounds.min.y as i64 + i64::from(gy),
            );
            if let (Ok(px), Ok(py)) = (u32::try_from(px), u32::try_from(py))
                && px < width
                && py < height
            {
                let cell = &mut sheet.pixels[(py * width + px) as usize];
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let ink = (255.0 * (1.0 - coverage.clamp(0.0, 1.0))) as u8;
                *cell = (*cell).min(ink);
            }
        });
    }
    sheet
}
