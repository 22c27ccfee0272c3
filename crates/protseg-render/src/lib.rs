//! Pictures of voxel sets: orthographic splats with simple shading, coloured by label, as PNG
//! stills or GIF animations, with lines and discs to draw trajectories and stick models over.
//!
//! No GPU and no display: every voxel is drawn as a small square into a depth buffer, and the
//! depth buffer's slope gives a normal for Lambertian shading, which is enough to read a body's
//! shape from a still picture.
//!
//! ```
//! use protseg_render::{Camera, Image, View, Viewport, render};
//! let points = vec![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]];
//! let colours = vec![[200, 0, 0]; 3];
//! let camera = Camera::new(View::FRONT, 2);
//! let viewport = Viewport::fit(&camera, [points.as_slice()], 64, 64, 1.0);
//! let image: Image = render(&points, &colours, &camera, &viewport);
//! assert_eq!((image.width, image.height), (64, 64));
//! assert!(image.to_png().unwrap().starts_with(b"\x89PNG"));
//! ```

use protseg_voxel::palette::Rgb;

/// What can go wrong while drawing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The PNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// The GIF encoder failed.
    #[error("GIF encoding failed: {0}")]
    Gif(#[from] gif::EncodingError),
    /// GIF frames are at most 65535 pixels on a side.
    #[error("{0} pixels is too large for a GIF frame")]
    TooLarge(u32),
    /// Every frame of an animation has the same size.
    #[error("an animation frame is {got:?} pixels, the animation {expected:?}")]
    FrameSize {
        /// The animation's size.
        expected: (u32, u32),
        /// The frame's.
        got: (u32, u32),
    },
}

/// Where the camera looks from: azimuth around the up axis and elevation above the horizon,
/// in degrees. With `z` up, the body faces `+y` and its right side is `+x`; azimuth 0 looks
/// at its front, azimuth 90 at its left side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Degrees around the up axis, counter-clockwise seen from above.
    pub azimuth: f64,
    /// Degrees above the horizon.
    pub elevation: f64,
}

impl View {
    /// From the front.
    pub const FRONT: View = View {
        azimuth: 0.0,
        elevation: 0.0,
    };
    /// From the body's left side (`-x`).
    pub const SIDE: View = View {
        azimuth: 90.0,
        elevation: 0.0,
    };
    /// From above.
    pub const TOP: View = View {
        azimuth: 0.0,
        elevation: 90.0,
    };
}

impl std::str::FromStr for View {
    type Err = String;

    /// `front`, `side`, `top`, or `AZIMUTH,ELEVATION` in degrees (e.g. `30,15`).
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "front" => return Ok(View::FRONT),
            "side" => return Ok(View::SIDE),
            "top" => return Ok(View::TOP),
            _ => {}
        }
        let bad = || format!("view '{text}': expected front, side, top or AZIMUTH,ELEVATION");
        let (a, e) = text.split_once(',').ok_or_else(bad)?;
        let (azimuth, elevation): (f64, f64) = (
            a.trim().parse().map_err(|_| bad())?,
            e.trim().parse().map_err(|_| bad())?,
        );
        if !(azimuth.is_finite() && elevation.is_finite() && elevation.abs() <= 90.0) {
            return Err(bad());
        }
        Ok(View { azimuth, elevation })
    }
}

type V3 = [f64; 3];

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// An orthographic camera: screen axes `right` and `up`, and `toward` the viewer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    up_axis: usize,
    right: V3,
    up: V3,
    toward: V3,
}

/// The point in the `z`-up frame (x right of the body, y its front, z up) that `p` is in a
/// frame whose up axis is `up_axis`: `y` up is read as `(x, y, z) -> (x, -z, y)`, the inverse
/// of the fixtures' `--up y`; `x` up as `(x, y, z) -> (y, z, x)`.
fn to_z_up(p: V3, up_axis: usize) -> V3 {
    match up_axis {
        0 => [p[1], p[2], p[0]],
        1 => [p[0], -p[2], p[1]],
        _ => p,
    }
}

impl Camera {
    /// A camera for `view`, with world axis `up_axis` (0, 1 or 2) pointing up.
    pub fn new(view: View, up_axis: usize) -> Self {
        let (sa, ca) = view.azimuth.to_radians().sin_cos();
        let (se, ce) = view.elevation.to_radians().sin_cos();
        // The horizontal direction toward the viewer: the body's front (+y) at azimuth 0,
        // its left side (-x) at azimuth 90.
        let horizontal = [-sa, ca, 0.0];
        let toward = [horizontal[0] * ce, horizontal[1] * ce, se];
        let up = [-horizontal[0] * se, -horizontal[1] * se, ce];
        // right = up x toward, so that (right, up, toward) is right-handed.
        let right = [
            up[1] * toward[2] - up[2] * toward[1],
            up[2] * toward[0] - up[0] * toward[2],
            up[0] * toward[1] - up[1] * toward[0],
        ];
        Camera {
            up_axis,
            right,
            up,
            toward,
        }
    }

    /// Screen coordinates (right, up) and depth (toward the viewer) of a point.
    pub fn project(&self, p: V3) -> (f64, f64, f64) {
        let q = to_z_up(p, self.up_axis);
        (dot(q, self.right), dot(q, self.up), dot(q, self.toward))
    }
}

/// The part of the screen plane that becomes the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewport {
    /// Screen coordinates of the picture's lower-left corner.
    pub min: [f64; 2],
    /// Pixels per world unit.
    pub scale: f64,
    /// Picture width, pixels.
    pub width: u32,
    /// Picture height, pixels.
    pub height: u32,
    /// World size of one splatted point (the voxel edge).
    pub point_size: f64,
}

impl Viewport {
    /// The viewport that shows all of `point_sets` through `camera` in a `width` x `height`
    /// picture with a 5% margin, centred; `point_size` is the voxel edge in world units.
    pub fn fit<'a>(
        camera: &Camera,
        point_sets: impl IntoIterator<Item = &'a [V3]>,
        width: u32,
        height: u32,
        point_size: f64,
    ) -> Self {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for set in point_sets {
            for &p in set {
                let (x, y, _) = camera.project(p);
                lo = [lo[0].min(x), lo[1].min(y)];
                hi = [hi[0].max(x), hi[1].max(y)];
            }
        }
        Viewport::bounding(lo, hi, width, height, point_size)
    }

    /// The viewport that shows the screen rectangle from `lo` to `hi` in a `width` x `height`
    /// picture with a 5% margin, centred (the unit square when the rectangle is empty).
    pub fn bounding(
        mut lo: [f64; 2],
        mut hi: [f64; 2],
        width: u32,
        height: u32,
        point_size: f64,
    ) -> Self {
        if !(lo[0].is_finite() && hi[0].is_finite()) {
            lo = [0.0, 0.0];
            hi = [1.0, 1.0];
        }
        let span = [
            (hi[0] - lo[0] + point_size).max(1e-9),
            (hi[1] - lo[1] + point_size).max(1e-9),
        ];
        let scale = 0.9 * (width as f64 / span[0]).min(height as f64 / span[1]);
        let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        Viewport::centred(centre, scale, width, height, point_size)
    }

    /// The viewport of the given `scale` (pixels per world unit) whose centre is the screen
    /// point `centre`.
    pub fn centred(centre: [f64; 2], scale: f64, width: u32, height: u32, point_size: f64) -> Self {
        Viewport {
            min: [
                centre[0] - width as f64 / (2.0 * scale),
                centre[1] - height as f64 / (2.0 * scale),
            ],
            scale,
            width,
            height,
            point_size,
        }
    }

    /// The pixel (column, row from the top, fractional) where `camera` shows world point `p`.
    pub fn pixel(&self, camera: &Camera, p: V3) -> [f64; 2] {
        let (x, y, _) = camera.project(p);
        [
            (x - self.min[0]) * self.scale,
            self.height as f64 - (y - self.min[1]) * self.scale,
        ]
    }

    /// The screen point at the centre of the picture.
    pub fn centre(&self) -> [f64; 2] {
        [
            self.min[0] + self.width as f64 / (2.0 * self.scale),
            self.min[1] + self.height as f64 / (2.0 * self.scale),
        ]
    }
}

/// An RGB picture, rows from the top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels, row by row from the top.
    pub pixels: Vec<Rgb>,
}

/// The background colour.
pub const BACKGROUND: Rgb = [255, 255, 255];

impl Image {
    /// A picture filled with [`BACKGROUND`].
    pub fn blank(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            pixels: vec![BACKGROUND; width as usize * height as usize],
        }
    }

    /// Pictures side by side, top-aligned, separated by `gap` background pixels.
    pub fn row(images: &[Image], gap: u32) -> Image {
        let width = images.iter().map(|i| i.width).sum::<u32>()
            + gap * images.len().saturating_sub(1) as u32;
        let height = images.iter().map(|i| i.height).max().unwrap_or(0);
        let mut out = Image::blank(width, height);
        let mut x0 = 0;
        for image in images {
            for y in 0..image.height {
                for x in 0..image.width {
                    out.pixels[(y * width + x0 + x) as usize] =
                        image.pixels[(y * image.width + x) as usize];
                }
            }
            x0 += image.width + gap;
        }
        out
    }

    /// Pictures one above the other, left-aligned, separated by `gap` background pixels.
    pub fn column(images: &[Image], gap: u32) -> Image {
        let width = images.iter().map(|i| i.width).max().unwrap_or(0);
        let height = images.iter().map(|i| i.height).sum::<u32>()
            + gap * images.len().saturating_sub(1) as u32;
        let mut out = Image::blank(width, height);
        let mut y0 = 0;
        for image in images {
            for y in 0..image.height {
                let start = ((y0 + y) * width) as usize;
                let src = (y * image.width) as usize;
                out.pixels[start..start + image.width as usize]
                    .copy_from_slice(&image.pixels[src..src + image.width as usize]);
            }
            y0 += image.height + gap;
        }
        out
    }

    /// Paints a filled disc of `radius` pixels centred at pixel `centre`.
    pub fn disc(&mut self, centre: [f64; 2], radius: f64, colour: Rgb) {
        let r2 = radius * radius;
        let y0 = (centre[1] - radius).floor().max(0.0) as u32;
        let y1 = ((centre[1] + radius).ceil().max(0.0) as u32).min(self.height);
        let x0 = (centre[0] - radius).floor().max(0.0) as u32;
        let x1 = ((centre[0] + radius).ceil().max(0.0) as u32).min(self.width);
        for y in y0..y1 {
            for x in x0..x1 {
                let (dx, dy) = (x as f64 + 0.5 - centre[0], y as f64 + 0.5 - centre[1]);
                if dx * dx + dy * dy <= r2 {
                    self.pixels[(y * self.width + x) as usize] = colour;
                }
            }
        }
    }

    /// Paints a segment `width` pixels thick (round ends) between pixels `a` and `b`.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], width: f64, colour: Rgb) {
        let length = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        if !length.is_finite() {
            return;
        }
        // Discs at most a quarter of the width apart leave no gaps.
        let steps = (length / (0.25 * width).max(0.25)).ceil().min(1e5) as usize;
        for i in 0..=steps {
            let t = if steps == 0 {
                0.0
            } else {
                i as f64 / steps as f64
            };
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            self.disc(p, width / 2.0, colour);
        }
    }

    /// The picture as PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> Result<Vec<u8>, Error> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(self.pixels.as_flattened())?;
        }
        Ok(bytes)
    }
}

/// A scatter plot of 2-D points, one colour each, the same scale on both axes, filling a
/// `width` x `height` picture with a 5% margin; the points in `marked` are drawn on top as
/// larger black-ringed discs.
pub fn scatter(
    points: &[[f64; 2]],
    colours: &[Rgb],
    marked: &[usize],
    width: u32,
    height: u32,
) -> Image {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in points
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
    {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    let viewport = Viewport::bounding(lo, hi, width, height, 0.0);
    let pixel = |p: [f64; 2]| {
        [
            (p[0] - viewport.min[0]) * viewport.scale,
            height as f64 - (p[1] - viewport.min[1]) * viewport.scale,
        ]
    };
    let mut image = Image::blank(width, height);
    for (p, c) in points.iter().zip(colours) {
        image.disc(pixel(*p), 1.5, *c);
    }
    for &i in marked.iter().filter(|&&i| i < points.len()) {
        image.disc(pixel(points[i]), 6.0, [0, 0, 0]);
        image.disc(
            pixel(points[i]),
            4.0,
            colours.get(i).copied().unwrap_or(BACKGROUND),
        );
    }
    image
}

/// An animated GIF being built in memory, one [`Image`] per frame, looping forever.
pub struct Animation {
    encoder: gif::Encoder<Vec<u8>>,
    size: (u16, u16),
    delay: u16,
}

impl Animation {
    /// An animation of `width` x `height` frames shown `fps` times a second (GIF counts
    /// delays in hundredths of a second, so the rate is rounded to one of 100 / n).
    pub fn new(width: u32, height: u32, fps: f64) -> Result<Self, Error> {
        let size = (
            u16::try_from(width).map_err(|_| Error::TooLarge(width))?,
            u16::try_from(height).map_err(|_| Error::TooLarge(height))?,
        );
        let mut encoder = gif::Encoder::new(Vec::new(), size.0, size.1, &[])?;
        encoder.set_repeat(gif::Repeat::Infinite)?;
        let delay = (100.0 / fps.max(0.01)).round().clamp(1.0, 65535.0) as u16;
        Ok(Animation {
            encoder,
            size,
            delay,
        })
    }

    /// Appends a frame, reduced to its own 256-colour palette (NeuQuant).
    pub fn push(&mut self, image: &Image) -> Result<(), Error> {
        if (image.width, image.height) != (self.size.0 as u32, self.size.1 as u32) {
            return Err(Error::FrameSize {
                expected: (self.size.0 as u32, self.size.1 as u32),
                got: (image.width, image.height),
            });
        }
        let mut frame =
            gif::Frame::from_rgb_speed(self.size.0, self.size.1, image.pixels.as_flattened(), 10);
        frame.delay = self.delay;
        self.encoder.write_frame(&frame)?;
        Ok(())
    }

    /// The GIF file's bytes.
    pub fn finish(self) -> Result<Vec<u8>, Error> {
        Ok(self.encoder.into_inner()?)
    }
}

/// Draws `points` (with one colour each) through `camera` into a new picture.
///
/// Each point is a square of the voxel's projected size; the nearest point wins each pixel.
/// Shading: a Lambertian light from the viewer's upper left, on normals estimated from the
/// depth buffer, plus an ambient term so that no colour goes black.
pub fn render(points: &[V3], colours: &[Rgb], camera: &Camera, viewport: &Viewport) -> Image {
    let (w, h) = (viewport.width as usize, viewport.height as usize);
    let mut depth = vec![f64::NEG_INFINITY; w * h];
    let mut colour = vec![BACKGROUND; w * h];
    let half = (0.5 * viewport.point_size * viewport.scale).max(0.5);
    for (p, c) in points.iter().zip(colours) {
        let (x, y, z) = camera.project(*p);
        let px = (x - viewport.min[0]) * viewport.scale;
        let py = h as f64 - (y - viewport.min[1]) * viewport.scale;
        let x0 = (px - half).floor().max(0.0) as usize;
        let x1 = ((px + half).ceil() as usize).min(w);
        let y0 = (py - half).floor().max(0.0) as usize;
        let y1 = ((py + half).ceil() as usize).min(h);
        for yy in y0..y1 {
            for xx in x0..x1 {
                let i = yy * w + xx;
                if z > depth[i] {
                    depth[i] = z;
                    colour[i] = *c;
                }
            }
        }
    }
    let light = {
        let l = [-0.4, 0.5, 0.77];
        let n = dot(l, l).sqrt();
        [l[0] / n, l[1] / n, l[2] / n]
    };
    let mut image = Image::blank(viewport.width, viewport.height);
    for yy in 0..h {
        for xx in 0..w {
            let i = yy * w + xx;
            if !depth[i].is_finite() {
                continue;
            }
            let at = |x: usize, y: usize| {
                let d = depth[y * w + x];
                if d.is_finite() { d } else { depth[i] }
            };
            // Depth slopes in world units per world unit of screen.
            let dx =
                (at((xx + 1).min(w - 1), yy) - at(xx.saturating_sub(1), yy)) * viewport.scale / 2.0;
            let dy =
                (at(xx, yy.saturating_sub(1)) - at(xx, (yy + 1).min(h - 1))) * viewport.scale / 2.0;
            let (dx, dy) = (dx.clamp(-4.0, 4.0), dy.clamp(-4.0, 4.0));
            let n = [-dx, -dy, 1.0];
            let norm = dot(n, n).sqrt();
            let lambert = (dot(n, light) / norm).max(0.0);
            let shade = 0.35 + 0.65 * lambert;
            image.pixels[i] = colour[i].map(|v| (v as f64 * shade).round().min(255.0) as u8);
        }
    }
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_view_puts_up_axis_up_and_left_side_on_the_right() {
        // Facing the body, its left hand (-x) is on the viewer's right.
        let cam = Camera::new(View::FRONT, 2);
        let (x, y, z) = cam.project([-1.0, 0.0, 2.0]);
        assert!(x > 0.0 && (y - 2.0).abs() < 1e-12 && z.abs() < 1e-12);
        let (_, _, toward) = cam.project([0.0, 1.0, 0.0]);
        assert!((toward - 1.0).abs() < 1e-12);
    }

    #[test]
    fn y_up_body_looks_like_its_z_up_version() {
        // (x, y, z) with z up becomes (x, z, -y) with y up.
        let z_up = Camera::new(View::FRONT, 2).project([0.3, 0.2, 1.5]);
        let y_up = Camera::new(View::FRONT, 1).project([0.3, 1.5, -0.2]);
        assert!((z_up.0 - y_up.0).abs() < 1e-12);
        assert!((z_up.1 - y_up.1).abs() < 1e-12);
        assert!((z_up.2 - y_up.2).abs() < 1e-12);
    }

    #[test]
    fn lines_discs_and_an_animation() {
        let mut img = Image::blank(20, 10);
        img.line([2.0, 5.0], [18.0, 5.0], 2.0, [0, 0, 0]);
        assert_eq!(img.pixels[5 * 20 + 10], [0, 0, 0]);
        assert_eq!(img.pixels[20 + 10], BACKGROUND);
        img.disc([100.0, -50.0], 3.0, [0, 0, 0]); // off the picture: nothing, no panic
        let mut gif = Animation::new(20, 10, 10.0).unwrap();
        gif.push(&img).unwrap();
        gif.push(&Image::blank(20, 10)).unwrap();
        assert!(matches!(
            gif.push(&Image::blank(2, 2)),
            Err(Error::FrameSize { .. })
        ));
        let bytes = gif.finish().unwrap();
        assert!(bytes.starts_with(b"GIF89a") && bytes.ends_with(b";"));
    }

    #[test]
    fn views_by_name_or_angles() {
        assert_eq!("side".parse::<View>(), Ok(View::SIDE));
        let v: View = "30, -15".parse().unwrap();
        assert_eq!((v.azimuth, v.elevation), (30.0, -15.0));
        for bad in ["", "back", "30", "a,b", "0,91", "nan,0"] {
            assert!(bad.parse::<View>().is_err(), "{bad}");
        }
    }

    #[test]
    fn nearest_point_wins() {
        let cam = Camera::new(View::FRONT, 2);
        let points = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let colours = [[255, 0, 0], [0, 0, 255]];
        let vp = Viewport::fit(&cam, [points.as_slice()], 9, 9, 1.0);
        let img = render(&points, &colours, &cam, &vp);
        let centre = img.pixels[4 * 9 + 4];
        assert!(centre[2] > 0 && centre[0] == 0, "{centre:?}");
    }
}
