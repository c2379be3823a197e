//! Animated GIF from RGB frames, with one fixed palette for every frame.
//!
//! A frame has a few solid colours (targets, robots, map) and the blends of translucent
//! sweeps and text edges. The palette holds the solid colours exactly, then a 6x6x6 colour
//! cube and a grey ramp; other pixels take their nearest entry through a 15-bit lookup
//! table. So a covered target keeps its exact colour in every frame, and quantizing costs a
//! table look-up per pixel instead of a per-frame palette search.

use plotters::style::RGBColor;

/// The palette and the look-up that maps any colour into it.
pub struct Palette {
    /// `[r, g, b]` per entry, at most 256 entries.
    colours: Vec<[u8; 3]>,
    /// The solid colours as `0xRRGGBB`, with their palette index.
    solid: Vec<(u32, u8)>,
    /// Nearest entry of each colour truncated to 5 bits per channel.
    nearest: Vec<u8>,
}

impl Palette {
    /// A palette holding `solid` exactly (at most 16 colours).
    pub fn new(solid: &[RGBColor]) -> Palette {
        assert!(solid.len() <= 16, "at most 16 solid colours");
        let mut colours: Vec<[u8; 3]> = solid.iter().map(|c| [c.0, c.1, c.2]).collect();
        let solid = solid
            .iter()
            .enumerate()
            .map(|(i, c)| (pack(c.0, c.1, c.2), i as u8))
            .collect();
        let level = |i: u32| (i * 51) as u8;
        for r in 0..6 {
            for g in 0..6 {
                for b in 0..6 {
                    colours.push([level(r), level(g), level(b)]);
                }
            }
        }
        let mut grey = 8u32;
        while colours.len() < 256 {
            colours.push([grey as u8; 3]);
            grey += 10;
        }
        let nearest = (0..1u32 << 15)
            .map(|key| {
                let channel = |shift: u32| (((key >> shift) & 31) << 3 | 4) as i32;
                let (r, g, b) = (channel(10), channel(5), channel(0));
                let distance = |c: &[u8; 3]| {
                    let d = |a: u8, b: i32| (i32::from(a) - b).pow(2);
                    d(c[0], r) * 3 + d(c[1], g) * 4 + d(c[2], b) * 2
                };
                (0..colours.len())
                    .min_by_key(|&i| distance(&colours[i]))
                    .expect("a non-empty palette") as u8
            })
            .collect();
        Palette {
            colours,
            solid,
            nearest,
        }
    }

    /// The palette as GIF wants it: `r, g, b` per entry.
    pub fn rgb(&self) -> Vec<u8> {
        self.colours.iter().flatten().copied().collect()
    }

    /// The palette index of every pixel of `rgb`.
    pub fn indices(&self, rgb: &[u8]) -> Vec<u8> {
        rgb.chunks_exact(3)
            .map(|p| {
                let packed = pack(p[0], p[1], p[2]);
                match self.solid.iter().find(|&&(c, _)| c == packed) {
                    Some(&(_, i)) => i,
                    None => {
                        let key = (u32::from(p[0]) >> 3) << 10
                            | (u32::from(p[1]) >> 3) << 5
                            | u32::from(p[2]) >> 3;
                        self.nearest[key as usize]
                    }
                }
            })
            .collect()
    }
}

fn pack(r: u8, g: u8, b: u8) -> u32 {
    u32::from(r) << 16 | u32::from(g) << 8 | u32::from(b)
}

/// An animated GIF being encoded in memory.
pub struct GifEncoder {
    encoder: gif::Encoder<Vec<u8>>,
    palette: Palette,
    size: (u16, u16),
    /// Frame delay in hundredths of a second.
    delay: u16,
}

impl GifEncoder {
    /// An endless animation of `size` frames, each shown `frame_ms`.
    pub fn new(
        size: (u32, u32),
        frame_ms: u32,
        palette: Palette,
    ) -> Result<GifEncoder, gif::EncodingError> {
        let too_big = || {
            gif::EncodingError::from(std::io::Error::other(format!(
                "a {} x {} frame is larger than GIF's 65535 x 65535",
                size.0, size.1
            )))
        };
        let size = (
            u16::try_from(size.0).map_err(|_| too_big())?,
            u16::try_from(size.1).map_err(|_| too_big())?,
        );
        let mut encoder = gif::Encoder::new(Vec::new(), size.0, size.1, &palette.rgb())?;
        encoder.set_repeat(gif::Repeat::Infinite)?;
        Ok(GifEncoder {
            encoder,
            palette,
            size,
            delay: (frame_ms.div_ceil(10)).clamp(1, u16::MAX.into()) as u16,
        })
    }

    /// Appends one RGB frame of the animation's size.
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), gif::EncodingError> {
        let mut frame = gif::Frame::from_indexed_pixels(
            self.size.0,
            self.size.1,
            self.palette.indices(rgb),
            None,
        );
        frame.delay = self.delay;
        self.encoder.write_frame(&frame)
    }

    /// The finished file's bytes.
    pub fn finish(self) -> Result<Vec<u8>, gif::EncodingError> {
        self.encoder.into_inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solid_colours_map_to_themselves_and_others_to_a_near_entry() {
        let solid = [RGBColor(0x1a, 0x9e, 0x3f), RGBColor(0xd6, 0x27, 0x28)];
        let p = Palette::new(&solid);
        assert_eq!(p.colours.len(), 256);
        let pixels = [
            0x1a, 0x9e, 0x3f, 0xd6, 0x27, 0x28, 250, 250, 250, 0x1b, 0x9e, 0x3f,
        ];
        let idx = p.indices(&pixels);
        assert_eq!(&idx[..2], &[0, 1]);
        for (i, &entry) in idx.iter().enumerate().skip(2) {
            let want = &pixels[i * 3..i * 3 + 3];
            let got = p.colours[entry as usize];
            let far = want
                .iter()
                .zip(got)
                .map(|(&a, b)| (i32::from(a) - i32::from(b)).abs())
                .max()
                .unwrap();
            assert!(far <= 30, "{want:?} -> {got:?}");
        }
    }
}
