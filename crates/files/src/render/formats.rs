//! Figures in the format their file's extension names: `.png`, `.svg` or `.pdf`. A figure is
//! drawn once, as SVG; PNG rasterizes that SVG (resvg) and PDF converts it (svg2pdf), so the
//! three look the same, with DejaVu Sans from the binary as the only font on every machine.
//! Each carries navfield's provenance: a PNG iTXt chunk, an SVG `<metadata>` element, the
//! PDF's document information (`Subject`).

use std::path::Path;
use std::sync::{Arc, OnceLock};

use resvg::{tiny_skia, usvg};

use crate::error::{Error, Result};
use crate::output::{OutputSet, encode_png};
use crate::provenance::{VERSION, svg_with_metadata};
use crate::render::print::{Print, SvgText};
use crate::render::svg::Figure;

/// A figure's file format, which the output's extension names (`Format::of`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// A raster: the SVG rasterized by resvg at its own size, the record in an iTXt chunk.
    Png,
    /// The SVG as drawn, vector and text included, the record in a `<metadata>` element.
    Svg,
    /// A one-page vector PDF converted by svg2pdf, the record as the document's `Subject`.
    Pdf,
}

impl Format {
    /// The format `path`'s extension names (PNG for a device or FIFO); `flag` names the
    /// option in the refusal.
    pub fn of(flag: &str, path: &Path) -> Result<Format> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            Some("pdf") => Ok(Format::Pdf),
            // A device or FIFO (/dev/stdout, a pipe) has no extension to go by: PNG.
            _ if crate::output::is_special(path) => Ok(Format::Png),
            _ => Err(Error::input(format!(
                "{flag} {}: pictures are written as .png, .svg or .pdf, by the file's extension",
                path.display()
            ))),
        }
    }
}

/// usvg's options with DejaVu Sans as every family, loaded once.
fn options() -> &'static usvg::Options<'static> {
    static OPTIONS: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPTIONS.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        db.set_serif_family("DejaVu Sans");
        db.set_monospace_family("DejaVu Sans");
        usvg::Options { fontdb: Arc::new(db), font_family: "DejaVu Sans".into(), ..usvg::Options::default() }
    })
}

fn tree(svg: &str) -> Result<usvg::Tree> {
    usvg::Tree::from_str(svg, options()).map_err(|e| Error::internal(format!("drawing the figure: {e}")))
}

/// The SVG rasterized at `scale` raster pixels per unit of its size, on white.
pub fn rasterize(svg: &str, scale: f64) -> Result<image::RgbImage> {
    let tree = tree(svg)?;
    let size = tree.size().to_int_size().scale_by(scale as f32).unwrap_or(tree.size().to_int_size());
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| Error::internal(format!("a figure of {} x {} pixels", size.width(), size.height())))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    let transform = tiny_skia::Transform::from_scale(scale as f32, scale as f32);
    resvg::render(&tree, transform, &mut pixmap.as_mut());
    // On white every pixel is opaque, so the premultiplied RGBA is plain RGBA. It is packed
    // to RGB in place: a second buffer would be a quarter of a gigabyte for an 8192² map.
    let mut rgb = pixmap.take();
    let n = rgb.len() / 4;
    for i in 0..n {
        rgb.copy_within(4 * i..4 * i + 3, 3 * i);
    }
    rgb.truncate(3 * n);
    rgb.shrink_to_fit();
    image::RgbImage::from_raw(size.width(), size.height(), rgb)
        .ok_or_else(|| Error::internal("rasterizing the figure"))
}

/// The SVG as a one-page PDF of `size_pt` (width and height in points), vector throughout,
/// with `record` as the document's subject.
pub fn pdf(svg: &str, size_pt: (f64, f64), record: &serde_json::Value) -> Result<Vec<u8>> {
    use pdf_writer::{Content, Finish, Name, Pdf, Rect, Ref, TextStr};
    let tree = tree(svg)?;
    let (chunk, svg_id) = svg2pdf::to_chunk(&tree, svg2pdf::ConversionOptions::default())
        .map_err(|e| Error::internal(format!("converting the figure to PDF: {e}")))?;
    let mut alloc = Ref::new(1);
    let (catalog, pages, page, content_id, info) =
        (alloc.bump(), alloc.bump(), alloc.bump(), alloc.bump(), alloc.bump());
    let mut map = std::collections::HashMap::new();
    let chunk = chunk.renumber(|old| *map.entry(old).or_insert_with(|| alloc.bump()));
    let svg_id = *map.get(&svg_id).ok_or_else(|| Error::internal("the figure's PDF object"))?;
    let (w, h) = (size_pt.0 as f32, size_pt.1 as f32);
    let mut doc = Pdf::new();
    doc.catalog(catalog).pages(pages);
    doc.pages(pages).kids([page]).count(1);
    let mut p = doc.page(page);
    p.media_box(Rect::new(0.0, 0.0, w, h));
    p.parent(pages);
    p.contents(content_id);
    p.resources().x_objects().pair(Name(b"figure"), svg_id);
    p.finish();
    let mut content = Content::new();
    content.transform([w, 0.0, 0.0, h, 0.0, 0.0]).x_object(Name(b"figure"));
    doc.stream(content_id, &content.finish());
    doc.extend(&chunk);
    let creator = format!("navfield {VERSION}");
    let subject = record.to_string();
    doc.document_info(info).creator(TextStr(&creator)).producer(TextStr(&creator)).subject(TextStr(&subject));
    Ok(doc.finish())
}

/// The least resolution of a PNG figure: raster text and lines stay sharp in print.
pub const MIN_PNG_DPI: f64 = 300.0;

/// How many raster pixels a PNG of `figure` printed at `print` takes per figure unit: one,
/// or the whole number that brings it to `MIN_PNG_DPI` (a map's pixels stay whole squares).
pub fn png_scale(figure: &Figure, print: &Print) -> f64 {
    let dpi = f64::from(figure.width.max(1)) / print.width_in();
    (MIN_PNG_DPI / dpi).ceil().max(1.0)
}

impl Format {
    /// The format named `png`, `svg` or `pdf`, as a request names it (the explorer's API).
    pub fn named(name: &str) -> Result<Format> {
        match name {
            "png" => Ok(Format::Png),
            "svg" => Ok(Format::Svg),
            "pdf" => Ok(Format::Pdf),
            _ => Err(Error::input(format!(
                "format '{}': figures are png, svg or pdf",
                navfield_math::text::printable(name)
            ))),
        }
    }

    /// The media type of the format, for an HTTP answer.
    pub fn media_type(self) -> &'static str {
        match self {
            Format::Png => "image/png",
            Format::Svg => "image/svg+xml",
            Format::Pdf => "application/pdf",
        }
    }
}

/// The bytes of `figure` in `format`, printed at `print` (SVG in points, the PDF's page,
/// the PNG's pHYs), with `record`: the one encoding of a figure, for files and for the
/// explorer's downloads alike.
pub fn figure_bytes(
    format: Format,
    figure: &Figure,
    print: &Print,
    record: &serde_json::Value,
) -> Result<Vec<u8>> {
    match format {
        Format::Svg => {
            let svg = figure.svg_printed(print);
            let svg = match print.svg_text {
                SvgText::Text => svg,
                SvgText::Paths => {
                    let options =
                        usvg::WriteOptions { preserve_text: false, ..usvg::WriteOptions::default() };
                    tree(&svg)?.to_string(&options)
                }
            };
            Ok(svg_with_metadata(&svg, record).into_bytes())
        }
        Format::Png => {
            // In the figure's own units, not the points the printed SVG declares.
            let img = rasterize(&figure.svg(), png_scale(figure, print))?;
            let dpi = f64::from(img.width()) / print.width_in();
            let mut bytes = Vec::new();
            encode_png(&mut bytes, &img, Some(dpi), record)
                .map_err(|e| Error::internal(format!("a PNG: {e}")))?;
            Ok(bytes)
        }
        Format::Pdf => pdf(&figure.svg(), figure.printed_size(print), record),
    }
}

/// Stages `figure` at `path` (declared before) in the format its extension names, printed
/// at `print`, with `record` (`figure_bytes`).
pub fn write_figure(
    outputs: &mut OutputSet,
    path: &Path,
    figure: &Figure,
    print: &Print,
    record: &serde_json::Value,
) -> Result<()> {
    let bytes = figure_bytes(Format::of("the figure", path)?, figure, print, record)?;
    outputs.write(path, |w| w.write_all(&bytes))
}
