//! Image files: what pbrt-v3's `Film "image" "string filename" ["out.exr"]` writes, and what
//! `pbrt-rs imgdiff` and the golden tests read.
//!
//! ```text
//! Film "image" "string filename" ["out.exr"]   # or "out.png", "out.pfm"
//! ```
//!
//! Formats follow pbrt-v3's `src/core/imageio.cpp`:
//! - `.exr`: RGB, written as 32-bit float (pbrt-v3 writes half; f32 loses nothing). Read: any
//!   RGB(A) EXR the `exr` crate decodes, including pbrt-v3's half-float PIZ files.
//! - `.png`: 8-bit sRGB, each channel `clamp(255 * GammaCorrect(v) + 0.5, 0, 255)` truncated,
//!   exactly pbrt-v3's `TO_BYTE`. Read: 8- or 16-bit, decoded to linear with pbrt's inverse curve.
//! - `.pfm`: pbrt-v3's writer layout: `PF\n<w> <h>\n-1.000000\n`, then little-endian `f32` RGB
//!   scanlines from the bottom row to the top row.
//!
//! Writes go to a temporary file in the destination directory that is renamed over the target
//! only when complete, so a failed write never leaves a truncated image behind.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use glam::IVec2;

/// A linear RGB image, row-major with the top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// An image of the given size filled with `value`.
    #[must_use]
    pub fn filled(width: usize, height: usize, value: [f32; 3]) -> Image {
        Image {
            width,
            height,
            pixels: vec![value; width * height],
        }
    }

    /// The pixel at column `x`, row `y` (row 0 is the top).
    ///
    /// # Panics
    /// If `(x, y)` is outside the image.
    #[must_use]
    pub fn get(&self, x: usize, y: usize) -> [f32; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside image"
        );
        self.pixels[y * self.width + x]
    }

    fn check_size(&self) -> Result<(), String> {
        if self.pixels.len() != self.width * self.height {
            return Err(format!(
                "image is {}x{} but has {} pixels",
                self.width,
                self.height,
                self.pixels.len()
            ));
        }
        Ok(())
    }
}

/// What [`write_image`] had to do to fit the data into the file format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteSummary {
    /// PNG only: pixels with any channel outside `[0, 1]` (or NaN) before clamping.
    pub clamped_pixels: usize,
}

/// The image formats pbrt-rs reads and writes, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Exr,
    Png,
    Pfm,
}

impl ImageFormat {
    /// The format for `path`'s extension (case-insensitive, like pbrt-v3's `HasExtension`).
    pub fn from_path(path: &Path) -> Result<ImageFormat, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("exr") => Ok(ImageFormat::Exr),
            Some("png") => Ok(ImageFormat::Png),
            Some("pfm") => Ok(ImageFormat::Pfm),
            _ => Err(format!(
                "{}: can't determine image file type from suffix (use .exr, .png or .pfm)",
                path.display()
            )),
        }
    }
}

/// pbrt's sRGB transfer curve (`GammaCorrect`), linear to display-encoded.
#[must_use]
pub fn gamma_correct(value: f32) -> f32 {
    if value <= 0.003_130_8 {
        return 12.92 * value;
    }
    1.055 * value.powf(1.0 / 2.4) - 0.055
}

/// pbrt's inverse sRGB curve (`InverseGammaCorrect`), display-encoded to linear.
#[must_use]
pub fn inverse_gamma_correct(value: f32) -> f32 {
    if value <= 0.04045 {
        return value * (1.0 / 12.92);
    }
    ((value + 0.055) * (1.0 / 1.055)).powf(2.4)
}

/// pbrt-v3's `TO_BYTE`: gamma-encode, scale, round and clamp to a byte. NaN maps to 0.
#[must_use]
pub fn to_srgb_byte(v: f32) -> u8 {
    let b = (255.0 * gamma_correct(v) + 0.5).clamp(0.0, 255.0);
    // `as u8` truncates like the C cast and maps NaN to 0 (C++ leaves that undefined).
    b as u8
}

/// Writes `img` to `path` in the format its extension names.
///
/// The data goes to a temporary file next to `path` that is renamed over `path` once complete;
/// on any error the temporary file is removed and `path` is untouched.
pub fn write_image(path: &Path, img: &Image) -> Result<WriteSummary, String> {
    write_image_in_frame(path, img, IVec2::ZERO, IVec2::ZERO)
}

/// Like [`write_image`], for an image that is the crop window of a larger frame, as pbrt-v3's
/// `WriteImage(name, rgb, outputBounds, totalResolution)`: an EXR gets the full frame as its
/// display window and `origin` as its data window's position; PNG and PFM ignore the frame,
/// as in pbrt-v3. A `full_resolution` with a zero side means "the image itself".
pub fn write_image_in_frame(
    path: &Path,
    img: &Image,
    origin: IVec2,
    full_resolution: IVec2,
) -> Result<WriteSummary, String> {
    img.check_size()?;
    let format = ImageFormat::from_path(path)?;
    if img.width == 0 || img.height == 0 {
        return Err(format!(
            "{}: refusing to write an empty image",
            path.display()
        ));
    }
    let tmp = temp_path(path);
    let result = match format {
        ImageFormat::Exr => {
            write_exr(&tmp, img, origin, full_resolution).map(|()| WriteSummary::default())
        }
        ImageFormat::Png => write_png(&tmp, img),
        ImageFormat::Pfm => write_pfm(&tmp, img).map(|()| WriteSummary::default()),
    };
    let result = result.and_then(|summary| {
        fs::rename(&tmp, path)
            .map(|()| summary)
            .map_err(|e| format!("{}: {e}", path.display()))
    });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Checks, before rendering, that [`write_image`] will be able to write `path`: the extension is
/// known and the directory exists and accepts a new file (a temporary file is created and
/// removed).
pub fn check_writable(path: &Path) -> Result<(), String> {
    ImageFormat::from_path(path)?;
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(format!(
            "{}: directory \"{}\" does not exist",
            path.display(),
            dir.display()
        ));
    }
    if path.is_dir() {
        return Err(format!("{}: is a directory", path.display()));
    }
    let tmp = temp_path(path);
    fs::File::create(&tmp).map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    fs::remove_file(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    Ok(())
}

/// Reads an `.exr`, `.pfm` or `.png` image as linear RGB; an error names the file.
pub fn read_image(path: &Path) -> Result<Image, String> {
    match ImageFormat::from_path(path)? {
        ImageFormat::Exr => read_exr(path),
        ImageFormat::Png => read_png(path),
        ImageFormat::Pfm => {
            let bytes = fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
            parse_pfm(&bytes).map_err(|e| format!("{}: {e}", path.display()))
        }
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A fresh hidden file name in `path`'s directory, keeping the extension for tools that care.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "image".into());
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    parent_dir(path).join(format!(".{stem}.{}-{n}.tmp.{ext}", std::process::id()))
}

fn write_exr(path: &Path, img: &Image, origin: IVec2, full: IVec2) -> Result<(), String> {
    use exr::prelude::{
        Encoding, Image as ExrImage, ImageAttributes, IntegerBounds, Layer, LayerAttributes,
        LineOrder, SpecificChannels, Vec2 as ExrVec2, WritableImage,
    };
    let channels = SpecificChannels::rgb(|p: ExrVec2<usize>| {
        let v = img.pixels[p.y() * img.width + p.x()];
        (v[0], v[1], v[2])
    });
    let position = ExrVec2(origin.x, origin.y);
    let layer = Layer::new(
        (img.width, img.height),
        LayerAttributes::default().with_position(position),
        // Blocks in file order, not in the order parallel compression finishes them, so the
        // same pixels always give the same bytes
        Encoding {
            line_order: LineOrder::Increasing,
            ..Encoding::default()
        },
        channels,
    );
    let display = if full.x > 0 && full.y > 0 {
        IntegerBounds::new(ExrVec2(0, 0), (full.x as usize, full.y as usize))
    } else {
        IntegerBounds::new(position, (img.width, img.height))
    };
    ExrImage::from_layers(ImageAttributes::new(display), vec![layer])
        .write()
        .to_file(path)
        .map_err(|e| format!("{}: writing EXR: {e}", path.display()))
}

fn read_exr(path: &Path) -> Result<Image, String> {
    use exr::prelude::read_first_rgba_layer_from_file;
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| Image::filled(resolution.width(), resolution.height(), [0.0; 3]),
        |img: &mut Image, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width;
            img.pixels[pos.y() * w + pos.x()] = [r, g, b];
        },
    )
    .map_err(|e| format!("{}: reading EXR: {e}", path.display()))?;
    Ok(image.layer_data.channel_data.pixels)
}

fn write_png(path: &Path, img: &Image) -> Result<WriteSummary, String> {
    let mut clamped_pixels = 0;
    let mut bytes = Vec::with_capacity(img.pixels.len() * 3);
    for p in &img.pixels {
        if p.iter().any(|v| !(0.0..=1.0).contains(v)) {
            clamped_pixels += 1;
        }
        bytes.extend(p.iter().map(|&v| to_srgb_byte(v)));
    }
    let (w, h) = (
        u32::try_from(img.width).map_err(|e| e.to_string())?,
        u32::try_from(img.height).map_err(|e| e.to_string())?,
    );
    let buf = image::RgbImage::from_raw(w, h, bytes).ok_or("PNG buffer size mismatch")?;
    buf.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| format!("{}: writing PNG: {e}", path.display()))?;
    Ok(WriteSummary { clamped_pixels })
}

fn read_png(path: &Path) -> Result<Image, String> {
    let dynimg = image::open(path).map_err(|e| format!("{}: reading PNG: {e}", path.display()))?;
    let (width, height) = (dynimg.width() as usize, dynimg.height() as usize);
    let pixels = match dynimg {
        image::DynamicImage::ImageLuma16(_)
        | image::DynamicImage::ImageLumaA16(_)
        | image::DynamicImage::ImageRgb16(_)
        | image::DynamicImage::ImageRgba16(_) => dynimg
            .to_rgb16()
            .pixels()
            .map(|p| p.0.map(|v| inverse_gamma_correct(f32::from(v) / 65535.0)))
            .collect(),
        _ => dynimg
            .to_rgb8()
            .pixels()
            .map(|p| p.0.map(|v| inverse_gamma_correct(f32::from(v) / 255.0)))
            .collect(),
    };
    Ok(Image {
        width,
        height,
        pixels,
    })
}

/// pbrt-v3's PFM layout: header, then little-endian `f32` RGB rows from bottom to top.
fn encode_pfm(img: &Image) -> Vec<u8> {
    let mut out = format!("PF\n{} {}\n{:.6}\n", img.width, img.height, -1.0f32).into_bytes();
    out.reserve(img.pixels.len() * 12);
    for row in img.pixels.chunks(img.width).rev() {
        for p in row {
            for v in p {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    out
}

fn write_pfm(path: &Path, img: &Image) -> Result<(), String> {
    let bytes = encode_pfm(img);
    let mut f = fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    f.write_all(&bytes)
        .and_then(|()| f.sync_all())
        .map_err(|e| format!("{}: writing PFM: {e}", path.display()))
}

/// Parses a PFM file ("PF" RGB or "Pf" grey): whitespace-separated header words, one
/// whitespace byte, then the raster; a negative scale means little-endian, and a scale whose
/// magnitude is not 1 multiplies the data (as pbrt-v3's reader does).
fn parse_pfm(bytes: &[u8]) -> Result<Image, String> {
    let mut pos = 0;
    let mut word = || -> Result<String, String> {
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if pos >= bytes.len() {
            return Err("PFM header truncated".into());
        }
        let w = String::from_utf8_lossy(&bytes[start..pos]).into_owned();
        pos += 1; // the single whitespace byte after each word
        Ok(w)
    };
    let channels = match word()?.as_str() {
        "PF" => 3,
        "Pf" => 1,
        other => return Err(format!("not a PFM file (magic \"{other}\")")),
    };
    let width: usize = word()?.parse().map_err(|_| "bad PFM width")?;
    let height: usize = word()?.parse().map_err(|_| "bad PFM height")?;
    let scale: f32 = word()?.parse().map_err(|_| "bad PFM scale")?;
    if width == 0 || height == 0 || width > 1 << 16 || height > 1 << 16 {
        return Err(format!("unsupported PFM size {width}x{height}"));
    }
    let n = width * height * channels;
    let data = bytes.get(pos..pos + 4 * n).ok_or("PFM raster truncated")?;
    let little = scale < 0.0;
    let mul = if scale.abs() != 1.0 { scale.abs() } else { 1.0 };
    let floats: Vec<f32> = data
        .chunks_exact(4)
        .map(|b| {
            let b = [b[0], b[1], b[2], b[3]];
            let v = if little {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            };
            v * mul
        })
        .collect();
    let mut pixels = Vec::with_capacity(width * height);
    for row in floats.chunks_exact(width * channels).rev() {
        for p in row.chunks_exact(channels) {
            pixels.push(if channels == 3 {
                [p[0], p[1], p[2]]
            } else {
                [p[0]; 3]
            });
        }
    }
    Ok(Image {
        width,
        height,
        pixels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir()
            .join(format!("pbrt-rs-imageio-{}", std::process::id()))
            .join(name);
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn gradient(w: usize, h: usize) -> Image {
        let mut img = Image::filled(w, h, [0.0; 3]);
        for y in 0..h {
            for x in 0..w {
                img.pixels[y * w + x] = [
                    x as f32 / w as f32,
                    y as f32 / h as f32 * 3.5,
                    0.001 * (x * y) as f32,
                ];
            }
        }
        img
    }

    fn only_file(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn exr_round_trip_is_exact() {
        let d = test_dir("exr");
        let img = gradient(13, 7);
        let p = d.join("a.exr");
        write_image(&p, &img).unwrap();
        assert_eq!(read_image(&p).unwrap(), img);
        assert_eq!(only_file(&d), vec!["a.exr".to_string()]);
    }

    /// An image big enough for many compressed blocks, which parallel compression finishes
    /// in varying order, is written to the same bytes every time.
    #[test]
    fn exr_bytes_are_deterministic() {
        let d = test_dir("exr-bytes");
        let img = gradient(400, 300);
        let first = d.join("first.exr");
        write_image(&first, &img).unwrap();
        let expected = fs::read(&first).unwrap();
        for k in 0..8 {
            let p = d.join(format!("again{k}.exr"));
            write_image(&p, &img).unwrap();
            assert!(fs::read(&p).unwrap() == expected, "write {k} differs");
        }
    }

    #[test]
    fn exr_crop_frame_round_trip() {
        let d = test_dir("exr-frame");
        let img = gradient(6, 4);
        let p = d.join("crop.exr");
        write_image_in_frame(&p, &img, IVec2::new(10, 20), IVec2::new(40, 30)).unwrap();
        // Like pbrt-v3's reader, the data window is what is read back.
        assert_eq!(read_image(&p).unwrap(), img);
        let meta = exr::meta::MetaData::read_from_file(&p, false).unwrap();
        let h = &meta.headers[0];
        assert_eq!(
            h.shared_attributes.display_window.size,
            exr::math::Vec2(40, 30)
        );
        assert_eq!(h.own_attributes.layer_position, exr::math::Vec2(10, 20));
    }

    #[test]
    fn pfm_round_trip_and_layout() {
        let d = test_dir("pfm");
        let img = gradient(5, 3);
        let p = d.join("a.pfm");
        write_image(&p, &img).unwrap();
        let bytes = fs::read(&p).unwrap();
        let header = b"PF\n5 3\n-1.000000\n";
        assert_eq!(&bytes[..header.len()], header);
        // First stored pixel is the bottom-left one.
        let first = f32::from_le_bytes(
            bytes[header.len() + 4..header.len() + 8]
                .try_into()
                .unwrap(),
        );
        assert_eq!(first, img.get(0, 2)[1]);
        assert_eq!(bytes.len(), header.len() + 5 * 3 * 12);
        assert_eq!(read_image(&p).unwrap(), img);
    }

    #[test]
    fn pfm_big_endian_and_scale() {
        let mut bytes = b"Pf 2 1\n2.0\n".to_vec();
        for v in [1.5f32, 0.25] {
            bytes.extend_from_slice(&v.to_be_bytes());
        }
        let img = parse_pfm(&bytes).unwrap();
        assert_eq!(img.pixels, vec![[3.0; 3], [0.5; 3]]);
        assert!(parse_pfm(b"PF 2 2\n-1\n\0\0").is_err());
        assert!(parse_pfm(b"P6 2 2\n-1\n").is_err());
    }

    #[test]
    fn png_round_trip_within_8_bits() {
        let d = test_dir("png");
        let mut img = gradient(16, 8);
        img.pixels[0] = [-0.5, 2.0, f32::NAN];
        let p = d.join("a.png");
        let summary = write_image(&p, &img).unwrap();
        // The gradient's green channel goes above 1 in the lower rows, plus pixel 0.
        let expected = img
            .pixels
            .iter()
            .filter(|p| p.iter().any(|v| !(0.0..=1.0).contains(v)))
            .count();
        assert_eq!(summary.clamped_pixels, expected);
        let back = read_image(&p).unwrap();
        assert_eq!(back.pixels[0], [0.0, 1.0, 0.0]);
        for (a, b) in img.pixels.iter().zip(&back.pixels).skip(1) {
            for c in 0..3 {
                let want = a[c].clamp(0.0, 1.0);
                // One 8-bit step of the sRGB curve is at most ~1/255 * 1.055 * 2.4 in linear.
                assert!((want - b[c]).abs() < 0.011, "{want} vs {}", b[c]);
                assert_eq!(to_srgb_byte(b[c]), to_srgb_byte(want));
            }
        }
    }

    #[test]
    fn png_bytes_match_pbrt_to_byte() {
        assert_eq!(to_srgb_byte(0.0), 0);
        assert_eq!(to_srgb_byte(1.0), 255);
        assert_eq!(to_srgb_byte(0.5), 188); // 255 * 0.735357 + 0.5 = 188.02
        assert_eq!(to_srgb_byte(0.001), 3); // 255 * 0.01292 + 0.5 = 3.79
        assert_eq!(to_srgb_byte(f32::NAN), 0);
        assert_eq!(to_srgb_byte(-1.0), 0);
        assert_eq!(to_srgb_byte(7.0), 255);
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let d = test_dir("fail");
        let missing = d.join("no-such-dir").join("a.exr");
        assert!(write_image(&missing, &gradient(2, 2)).is_err());
        assert!(check_writable(&missing).is_err());
        // A directory in the way of the rename: the temp file must be cleaned up.
        let blocker = d.join("b.pfm");
        fs::create_dir(&blocker).unwrap();
        fs::write(blocker.join("keep"), b"x").unwrap();
        assert!(write_image(&blocker, &gradient(2, 2)).is_err());
        assert_eq!(only_file(&d), vec!["b.pfm".to_string()]);
        // Inconsistent image: nothing written.
        let bad = Image {
            width: 3,
            height: 3,
            pixels: vec![[0.0; 3]; 2],
        };
        assert!(write_image(&d.join("c.exr"), &bad).is_err());
        assert_eq!(only_file(&d), vec!["b.pfm".to_string()]);
    }

    #[cfg(unix)]
    #[test]
    fn unwritable_directory_is_refused() {
        use std::os::unix::fs::PermissionsExt;
        let d = test_dir("readonly");
        fs::set_permissions(&d, fs::Permissions::from_mode(0o555)).unwrap();
        let p = d.join("a.png");
        let probe = fs::File::create(d.join("probe"));
        if probe.is_ok() {
            // Running as root: permissions are not enforced, nothing to test.
            let _ = fs::remove_file(d.join("probe"));
        } else {
            assert!(check_writable(&p).is_err());
            assert!(write_image(&p, &gradient(2, 2)).is_err());
            assert!(only_file(&d).is_empty());
        }
        fs::set_permissions(&d, fs::Permissions::from_mode(0o755)).unwrap();
    }

    #[test]
    fn check_writable_extensions() {
        let d = test_dir("check");
        assert!(check_writable(&d.join("x.exr")).is_ok());
        assert!(check_writable(&d.join("x.PNG")).is_ok());
        assert!(check_writable(&d.join("x.pfm")).is_ok());
        assert!(check_writable(&d.join("x.tga")).is_err());
        assert!(check_writable(&d.join("x")).is_err());
        assert!(only_file(&d).is_empty());
    }

    #[test]
    fn reads_pbrt_v3_half_exr() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("golden/pbrt-v3/synthetic/a_point_shadow_16.exr");
        let img = read_image(&p).unwrap();
        assert!(img.width > 0 && img.height > 0);
        assert_eq!(img.pixels.len(), img.width * img.height);
        assert!(img
            .pixels
            .iter()
            .flatten()
            .all(|v| v.is_finite() && *v >= 0.0));
        assert!(img.pixels.iter().flatten().any(|v| *v > 0.0));
    }
}
