//! Animated pictures: a sequence of laid-out [`Picture`]s of one size as an
//! APNG (an animated PNG, which every current browser plays; a viewer
//! without APNG shows the first frame), through the `png` crate.
//!
//! Every frame is a whole RGB image (no frame deltas), shown for the
//! frame's delay in seconds as a fraction `num / den`; the animation loops
//! forever. The same frames give the same bytes.

use std::path::Path;

use super::picture::{picture_rgb, write_bytes};
use super::{Picture, RenderError};

/// The frames as APNG bytes, each shown `delay` = (num, den) seconds.
/// Fails for no frames, or frames of different sizes.
pub fn apng(frames: &[Picture], delay: (u16, u16)) -> Result<Vec<u8>, RenderError> {
    let Some(first) = frames.first() else {
        return Err(RenderError::Draw("an animation needs at least one frame".into()));
    };
    let (w, h) = (first.width, first.height);
    if let Some((k, f)) = frames.iter().enumerate().find(|(_, f)| (f.width, f.height) != (w, h)) {
        return Err(RenderError::Draw(format!(
            "frame {k} is {} x {} px, the first {w} x {h}",
            f.width, f.height
        )));
    }
    let count = u32::try_from(frames.len()).map_err(|_| RenderError::Draw("too many frames".into()))?;
    let png_error = |e: png::EncodingError| RenderError::Draw(format!("APNG: {e}"));
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Best);
        encoder.set_animated(count, 0).map_err(png_error)?;
        encoder.set_frame_delay(delay.0, delay.1).map_err(png_error)?;
        let mut writer = encoder.write_header().map_err(png_error)?;
        for frame in frames {
            let (pixels, _, _) = picture_rgb(frame)?;
            writer.write_image_data(&pixels).map_err(png_error)?;
        }
        writer.finish().map_err(png_error)?;
    }
    Ok(bytes)
}

/// Write the frames to `path` as an APNG, whole or not at all.
pub fn write_apng(frames: &[Picture], delay: (u16, u16), path: &Path) -> Result<(), RenderError> {
    write_bytes(path, &apng(frames, delay)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Shape;

    fn frame(k: i32) -> Picture {
        Picture {
            width: 20,
            height: 10,
            shapes: vec![
                Shape::Rect {
                    x0: 0,
                    y0: 0,
                    x1: 20,
                    y1: 10,
                    color: (255, 255, 255),
                    filled: true,
                },
                Shape::Rect {
                    x0: k,
                    y0: 2,
                    x1: k + 3,
                    y1: 5,
                    color: (200, 0, 0),
                    filled: true,
                },
            ],
        }
    }

    /// Decodes every frame: the count, the delay, and the moving square on
    /// its pixels in each.
    #[test]
    fn every_frame_is_in_the_file_in_order() {
        let frames: Vec<Picture> = (0..5).map(|k| frame(3 * k)).collect();
        let bytes = apng(&frames, (1, 5)).expect("encoded");
        assert_eq!(bytes, apng(&frames, (1, 5)).expect("encoded"), "the same bytes");
        let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
        let mut reader = decoder.read_info().expect("a png");
        let control = reader.info().animation_control.expect("an APNG");
        assert_eq!((control.num_frames, control.num_plays), (5, 0));
        let mut buf = vec![0; reader.output_buffer_size()];
        for k in 0..5usize {
            let info = reader.next_frame(&mut buf).expect("a frame");
            assert_eq!((info.width, info.height), (20, 10));
            let fc = reader.info().frame_control.expect("frame control");
            assert_eq!((fc.delay_num, fc.delay_den), (1, 5));
            let at = |x: usize, y: usize| {
                let i = 3 * (y * 20 + x);
                (buf[i], buf[i + 1], buf[i + 2])
            };
            assert_eq!(at(3 * k + 1, 3), (200, 0, 0), "frame {k}: the square");
            assert_eq!(at((3 * k + 10) % 20, 8), (255, 255, 255), "frame {k}: the floor");
        }
        assert!(reader.next_frame(&mut buf).is_err(), "no sixth frame");
    }

    #[test]
    fn no_frames_or_frames_of_two_sizes_are_errors() {
        assert!(apng(&[], (1, 5)).is_err());
        let mut small = frame(0);
        small.width = 10;
        assert!(apng(&[frame(0), small], (1, 5)).is_err());
    }
}
