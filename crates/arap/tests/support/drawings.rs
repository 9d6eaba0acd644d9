//! Generated pictures whose true silhouette is known exactly.
//!
//! Every shape is a signed distance function `d` in pixels (negative inside),
//! evaluated at pixel centres; ink covers a pixel by `clamp(½ − d, 0, 1)`, a
//! one-pixel anti-aliasing ramp, widened by `Sheet::blur` for a photo.
//!
//! A photo of a drawing is `light(p) · reflectance(p)`: the paper's or ink's
//! reflectance lit by an uneven light (a gradient across the sheet, a soft
//! shadow at one side), with paper fibres, sensor noise and JPEG
//! compression on top. The true silhouette is what a person would cut out:
//! the inside of every drawn outline, every filled shape and every stroke.

use image::{Rgb, RgbImage, Rgba, RgbaImage};

pub type Vec2 = [f64; 2];

fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn length(v: Vec2) -> f64 {
    v[0].hypot(v[1])
}

pub fn circle(p: Vec2, centre: Vec2, radius: f64) -> f64 {
    length(sub(p, centre)) - radius
}

/// Distance from `p` to the segment `ab`.
pub fn segment(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let (pa, ba) = (sub(p, a), sub(b, a));
    let t = ((pa[0] * ba[0] + pa[1] * ba[1]) / (ba[0] * ba[0] + ba[1] * ba[1]).max(1e-12)).clamp(0.0, 1.0);
    length([pa[0] - t * ba[0], pa[1] - t * ba[1]])
}

pub fn capsule(p: Vec2, a: Vec2, b: Vec2, radius: f64) -> f64 {
    segment(p, a, b) - radius
}

/// An axis-aligned ellipse (approximate distance, exact on the axes).
pub fn ellipse(p: Vec2, centre: Vec2, radii: Vec2) -> f64 {
    let q = sub(p, centre);
    (length([q[0] / radii[0], q[1] / radii[1]]) - 1.0) * radii[0].min(radii[1])
}

/// Signed distance to a closed polygon (even-odd inside).
pub fn polygon(p: Vec2, points: &[Vec2]) -> f64 {
    let n = points.len();
    let mut d = f64::INFINITY;
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        d = d.min(segment(p, a, b));
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) {
            inside = !inside;
        }
    }
    if inside { -d } else { d }
}

fn coverage(d: f64) -> f64 {
    (0.5 - d).clamp(0.0, 1.0)
}

fn mix(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

fn to_byte(v: f64) -> u8 {
    (v * 255.0).round().clamp(0.0, 255.0) as u8
}

/// A picture on transparency and its silhouette (alpha ≥ 128).
pub struct AlphaPicture {
    pub name: &'static str,
    pub image: RgbaImage,
    pub mask: Vec<bool>,
}

/// Draws `sdf` (pixels, negative inside) over a transparent `size × size`
/// picture with a colour pattern.
pub fn alpha_picture(name: &'static str, size: u32, sdf: impl Fn(Vec2) -> f64) -> AlphaPicture {
    let image = RgbaImage::from_fn(size, size, |x, y| {
        let p = [f64::from(x) + 0.5, f64::from(y) + 0.5];
        let a = coverage(sdf(p));
        let shade = 0.5 + 0.4 * ((p[0] / 17.0).sin() * (p[1] / 23.0).cos());
        Rgba([to_byte(shade), to_byte(0.3 + 0.4 * shade), 90, to_byte(a)])
    });
    let mask = image.pixels().map(|p| p[3] >= 128).collect();
    AlphaPicture { name, image, mask }
}

/// A seven-pointed star whose spikes narrow to sharp tips (600 x 600).
pub fn star() -> AlphaPicture {
    let points: Vec<Vec2> = (0..14)
        .map(|k| {
            let angle = std::f64::consts::PI * f64::from(k) / 7.0 - 0.3;
            let r = if k % 2 == 0 { 280.0 } else { 55.0 };
            [300.0 + r * angle.cos(), 300.0 + r * angle.sin()]
        })
        .collect();
    alpha_picture("star", 600, |p| polygon(p, &points))
}

/// A hand: a palm and five thin fingers a few pixels apart (600 x 600).
pub fn hand() -> AlphaPicture {
    let fingers: [(Vec2, Vec2, f64); 5] = [
        ([230.0, 330.0], [120.0, 240.0], 11.0), // thumb
        ([255.0, 270.0], [215.0, 70.0], 7.0),
        ([290.0, 265.0], [285.0, 50.0], 6.5),
        ([325.0, 270.0], [350.0, 65.0], 6.0),
        ([355.0, 285.0], [420.0, 120.0], 5.0),
    ];
    alpha_picture("hand", 600, move |p| {
        let palm = ellipse(p, [300.0, 360.0], [75.0, 95.0]);
        let wrist = capsule(p, [300.0, 430.0], [300.0, 560.0], 48.0);
        fingers.iter().fold(palm.min(wrist), |d, &(a, b, r)| d.min(capsule(p, a, b, r)))
    })
}

/// A head with spiky hair: triangles narrowing to one-pixel tips (600 x 600).
pub fn hair() -> AlphaPicture {
    let spikes: Vec<[Vec2; 3]> = (0..11)
        .map(|k| {
            let angle = std::f64::consts::PI * (1.05 + 0.9 * f64::from(k) / 10.0);
            let (c, s) = (angle.cos(), angle.sin());
            let base = 140.0;
            let tip = 215.0 + 40.0 * f64::from(k % 3);
            let half = 0.09;
            let at = |r: f64, a: f64| [300.0 + r * a.cos(), 330.0 + r * a.sin()];
            [at(base, angle - half), [300.0 + tip * c, 330.0 + tip * s], at(base, angle + half)]
        })
        .collect();
    alpha_picture("hair", 600, move |p| {
        let head = circle(p, [300.0, 330.0], 150.0);
        spikes.iter().fold(head, |d, spike| d.min(polygon(p, spike)))
    })
}

/// How a piece of a drawing is drawn.
#[derive(Clone, Copy)]
pub enum Style {
    /// The outline of a closed shape, `width` pixels wide, in ink.
    Outline { width: f64 },
    /// A closed shape filled with `colour`, outlined in ink `outline` pixels wide (0: none).
    Filled { colour: [f64; 3], outline: f64 },
    /// A stroke: the sdf is the distance to its centre line, inked within `radius`.
    Stroke { radius: f64 },
}

pub struct Piece {
    pub sdf: Box<dyn Fn(Vec2) -> f64 + Send + Sync>,
    pub style: Style,
}

impl Piece {
    pub fn outline(width: f64, sdf: impl Fn(Vec2) -> f64 + Send + Sync + 'static) -> Self {
        Self { sdf: Box::new(sdf), style: Style::Outline { width } }
    }

    pub fn filled(colour: [f64; 3], outline: f64, sdf: impl Fn(Vec2) -> f64 + Send + Sync + 'static) -> Self {
        Self { sdf: Box::new(sdf), style: Style::Filled { colour, outline } }
    }

    /// A polyline stroke of `radius` (half its width).
    pub fn stroke(radius: f64, points: Vec<Vec2>) -> Self {
        let sdf = move |p: Vec2| points.windows(2).map(|w| segment(p, w[0], w[1])).fold(f64::INFINITY, f64::min);
        Self { sdf: Box::new(sdf), style: Style::Stroke { radius } }
    }

    /// Signed distance to the piece's silhouette; strokes thinner than
    /// `min_radius` count as that thick (what a meshable silhouette needs).
    fn silhouette(&self, p: Vec2, min_radius: f64) -> f64 {
        let d = (self.sdf)(p);
        match self.style {
            Style::Outline { width } => d - 0.5 * width,
            Style::Filled { outline, .. } => d - 0.5 * outline,
            Style::Stroke { radius } => d - radius.max(min_radius),
        }
    }
}

/// A drawing: pieces drawn in order on a sheet of `width × height` pixels.
pub struct Drawing {
    pub name: &'static str,
    pub width: u32,
    pub height: u32,
    pub pieces: Vec<Piece>,
    /// How many separate parts it has.
    pub parts: usize,
}

pub const INK: [f64; 3] = [0.08, 0.07, 0.1];

impl Drawing {
    /// The true silhouette, pixel centres row-major from the top row;
    /// strokes count as at least `min_radius` thick.
    pub fn truth(&self, min_radius: f64) -> Vec<bool> {
        let mut out = Vec::with_capacity((self.width * self.height) as usize);
        for y in 0..self.height {
            for x in 0..self.width {
                let p = [f64::from(x) + 0.5, f64::from(y) + 0.5];
                out.push(self.pieces.iter().any(|piece| piece.silhouette(p, min_radius) <= 0.0));
            }
        }
        out
    }

    /// Reflectance at `p` on white paper `paper`, with ink ramps widened to `blur` pixels.
    fn reflectance(&self, p: Vec2, paper: [f64; 3], blur: f64) -> [f64; 3] {
        let cover = |d: f64| (0.5 - d / blur).clamp(0.0, 1.0);
        let mut c = paper;
        for piece in &self.pieces {
            let d = (piece.sdf)(p);
            match piece.style {
                Style::Outline { width } => c = mix(c, INK, cover(d.abs() - 0.5 * width)),
                Style::Filled { colour, outline } => {
                    c = mix(c, colour, cover(d));
                    if outline > 0.0 {
                        c = mix(c, INK, cover(d.abs() - 0.5 * outline));
                    }
                }
                Style::Stroke { radius } => c = mix(c, INK, cover(d - radius)),
            }
        }
        c
    }
}

/// The sheet and the camera: lighting, paper, noise, compression.
#[derive(Clone, Copy, Debug)]
pub struct Sheet {
    /// The paper's colour.
    pub paper: [f64; 3],
    /// The light falls off by this fraction from the top-right to the bottom-left corner.
    pub gradient: f64,
    /// A soft shadow at the left side darkens the paper by this fraction at the edge.
    pub shadow: f64,
    /// The shadow's width, as a fraction of the sheet's width.
    pub shadow_width: f64,
    /// Paper fibres: relative amplitude of a fine texture.
    pub texture: f64,
    /// Sensor noise: standard deviation in levels (of 255).
    pub noise: f64,
    /// Ink edges are this many pixels wide (1: a sharp scan).
    pub blur: f64,
    /// JPEG quality, or none for a lossless picture.
    pub jpeg_quality: Option<u8>,
    pub seed: u64,
}

impl Default for Sheet {
    /// A phone photo: off-white paper, 25 % light fall-off, a 35 % shadow
    /// over the left eighth, fibres, noise and JPEG at quality 80.
    fn default() -> Self {
        Self {
            paper: [0.94, 0.92, 0.86],
            gradient: 0.25,
            shadow: 0.35,
            shadow_width: 0.12,
            texture: 0.025,
            noise: 3.0,
            blur: 1.6,
            jpeg_quality: Some(80),
            seed: 7,
        }
    }
}

/// A photo of a drawing: the file bytes (JPEG, or PNG without alpha), the
/// pixels as decoded, and the drawing itself.
pub struct Photo {
    pub bytes: Vec<u8>,
    pub rgb: RgbImage,
}

impl Photo {
    pub fn rgba(&self) -> RgbaImage {
        image::DynamicImage::ImageRgb8(self.rgb.clone()).into_rgba8()
    }
}

/// A small fast hash to [0, 1).
fn hash(mut x: u64) -> f64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// Value noise in [-1, 1] with features about `scale` pixels across.
fn value_noise(p: Vec2, scale: f64, seed: u64) -> f64 {
    let (x, y) = (p[0] / scale, p[1] / scale);
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (x - xi, y - yi);
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let at = |i: f64, j: f64| {
        hash(seed ^ ((i as i64 as u64).wrapping_mul(0x1f1f_1f1f) ^ (j as i64 as u64).wrapping_mul(0x0007_7771_1113)))
            * 2.0
            - 1.0
    };
    let (sx, sy) = (smooth(fx), smooth(fy));
    let top = at(xi, yi) + (at(xi + 1.0, yi) - at(xi, yi)) * sx;
    let bottom = at(xi, yi + 1.0) + (at(xi + 1.0, yi + 1.0) - at(xi, yi + 1.0)) * sx;
    top + (bottom - top) * sy
}

/// A standard normal sample from two hashes (Box–Muller).
fn gaussian(seed: u64) -> f64 {
    let u = hash(seed).max(1e-12);
    let v = hash(seed ^ 0xdead_beef_cafe);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// Photographs `drawing` on `sheet`.
pub fn photograph(drawing: &Drawing, sheet: &Sheet) -> Photo {
    let (w, h) = (drawing.width, drawing.height);
    let (fw, fh) = (f64::from(w), f64::from(h));
    let rgb = RgbImage::from_fn(w, h, |x, y| {
        let p = [f64::from(x) + 0.5, f64::from(y) + 0.5];
        // Light: falls off towards the bottom-left, and a soft shadow on the left.
        let along = 0.5 * ((fw - p[0]) / fw + p[1] / fh);
        let mut light = 1.0 - sheet.gradient * along;
        let s = (1.0 - p[0] / (sheet.shadow_width * fw)).clamp(0.0, 1.0);
        light *= 1.0 - sheet.shadow * s * s * (3.0 - 2.0 * s);
        let fibres =
            1.0 + sheet.texture * (0.6 * value_noise(p, 2.5, sheet.seed) + 0.4 * value_noise(p, 11.0, sheet.seed ^ 5));
        let c = drawing.reflectance(p, sheet.paper, sheet.blur);
        let index = u64::from(y) * u64::from(w) + u64::from(x);
        let mut out = [0u8; 3];
        for k in 0..3 {
            let noise = sheet.noise / 255.0 * gaussian(sheet.seed.wrapping_mul(31) ^ (index * 3 + k as u64));
            out[k] = to_byte(c[k] * light * fibres + noise);
        }
        Rgb(out)
    });
    let mut bytes = Vec::new();
    match sheet.jpeg_quality {
        Some(quality) => {
            let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality);
            rgb.write_with_encoder(encoder).unwrap();
        }
        None => rgb.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap(),
    }
    let rgb = image::load_from_memory(&bytes).unwrap().into_rgb8();
    Photo { bytes, rgb }
}

/// The figure of the bundled pictures as parts (head, body, arms, legs) on
/// a `width × height` sheet, scaled from a 512-pixel design.
fn figure_parts(offset: Vec2, scale: f64) -> impl Fn(Vec2) -> f64 + Send + Sync + Clone {
    move |p: Vec2| {
        let q = [(p[0] - offset[0]) / scale, (p[1] - offset[1]) / scale];
        let head = circle(q, [256.0, 120.0], 82.0);
        let body = ellipse(q, [256.0, 300.0], [96.0, 112.0]);
        let left_arm = capsule(q, [190.0, 255.0], [78.0, 170.0], 26.0);
        let right_arm = capsule(q, [322.0, 260.0], [436.0, 330.0], 26.0);
        let left_leg = capsule(q, [215.0, 385.0], [190.0, 470.0], 30.0);
        let right_leg = capsule(q, [297.0, 385.0], [324.0, 470.0], 30.0);
        [head, body, left_arm, right_arm, left_leg, right_leg].iter().copied().fold(f64::INFINITY, f64::min) * scale
    }
}

/// An outline drawing: a figure drawn as one closed outline (so its inside
/// is paper enclosed by ink), with eyes and a smile inside.
pub fn outline_figure(width: u32, height: u32) -> Drawing {
    let scale = f64::from(height) / 560.0;
    let offset = [0.5 * f64::from(width) - 256.0 * scale, 20.0 * scale];
    let body = figure_parts(offset, scale);
    let at = move |x: f64, y: f64| [offset[0] + x * scale, offset[1] + y * scale];
    let stroke = (3.0 * scale).max(2.5);
    let (eye_l, eye_r) = (at(226.0, 105.0), at(286.0, 105.0));
    let eye_radius = 9.0 * scale;
    Drawing {
        name: "outline figure",
        width,
        height,
        pieces: vec![
            Piece::outline(stroke, body),
            Piece::filled(INK, 0.0, move |p| circle(p, eye_l, eye_radius).min(circle(p, eye_r, eye_radius))),
            Piece::stroke(0.5 * stroke, vec![at(220.0, 150.0), at(256.0, 168.0), at(292.0, 150.0)]),
        ],
        parts: 1,
    }
}

/// A filled drawing: marker colours inside ink outlines, and a ball apart.
pub fn filled_figure(width: u32, height: u32) -> Drawing {
    let scale = f64::from(height) / 560.0;
    let offset = [0.4 * f64::from(width) - 256.0 * scale, 20.0 * scale];
    let body = figure_parts(offset, scale);
    let at = move |x: f64, y: f64| [offset[0] + x * scale, offset[1] + y * scale];
    let head = move |p: Vec2| circle(p, at(256.0, 120.0), 82.0 * scale);
    let ball_centre = at(560.0, 420.0);
    let ball_radius = 45.0 * scale;
    let outline = (2.5 * scale).max(2.0);
    Drawing {
        name: "filled figure",
        width,
        height,
        pieces: vec![
            Piece::filled([0.85, 0.22, 0.2], outline, body),
            Piece::filled([0.98, 0.82, 0.35], outline, head),
            Piece::filled([0.2, 0.45, 0.85], outline, move |p| circle(p, ball_centre, ball_radius)),
        ],
        parts: 2,
    }
}

/// A stick figure: an outlined head and 3-pixel lines for the body, arms
/// and legs; and a separate sun in the corner, drawn as a circle.
pub fn stick_figure(width: u32, height: u32) -> Drawing {
    let (w, h) = (f64::from(width), f64::from(height));
    let s = h / 600.0;
    let cx = 0.45 * w;
    let at = move |x: f64, y: f64| [cx + x * s, y * s];
    let radius = 1.5;
    let (head_centre, head_radius) = (at(0.0, 120.0), 55.0 * s);
    let (sun_centre, sun_radius) = ([0.85 * w, 0.17 * h], 35.0 * s);
    Drawing {
        name: "stick figure",
        width,
        height,
        pieces: vec![
            Piece::outline(2.0 * radius, move |p| circle(p, head_centre, head_radius)),
            Piece::stroke(radius, vec![at(0.0, 175.0), at(0.0, 360.0)]),
            Piece::stroke(radius, vec![at(-110.0, 200.0), at(0.0, 240.0), at(120.0, 190.0)]),
            Piece::stroke(radius, vec![at(-80.0, 540.0), at(0.0, 360.0), at(85.0, 545.0)]),
            Piece::outline(2.0 * radius, move |p| circle(p, sun_centre, sun_radius)),
        ],
        parts: 2,
    }
}

/// Two outline figures side by side, well apart.
pub fn two_figures(width: u32, height: u32) -> Drawing {
    let scale = f64::from(height) / 620.0;
    let left = figure_parts([0.27 * f64::from(width) - 256.0 * scale, 40.0 * scale], scale);
    let right = figure_parts([0.73 * f64::from(width) - 256.0 * scale, 40.0 * scale], scale);
    let stroke = (3.0 * scale).max(2.5);
    Drawing {
        name: "two figures",
        width,
        height,
        pieces: vec![Piece::outline(stroke, left), Piece::outline(stroke, right)],
        parts: 2,
    }
}

/// A scene photo whose border is anything but uniform: sky, hills, a tree
/// and a path crossing the frame.
pub fn scene(width: u32, height: u32) -> Photo {
    let (fw, fh) = (f64::from(width), f64::from(height));
    let rgb = RgbImage::from_fn(width, height, |x, y| {
        let p = [f64::from(x) + 0.5, f64::from(y) + 0.5];
        let hill = 0.55 * fh + 0.08 * fh * (p[0] / fw * 7.0).sin();
        let mut c = if p[1] < hill {
            mix([0.35, 0.55, 0.95], [0.9, 0.93, 1.0], p[1] / hill)
        } else {
            let grass = 0.5 + 0.5 * value_noise(p, 6.0, 3);
            mix([0.15, 0.45, 0.12], [0.4, 0.7, 0.2], grass)
        };
        let trunk = capsule(p, [0.8 * fw, fh], [0.8 * fw, 0.4 * fh], 0.03 * fw);
        let crown = circle(p, [0.8 * fw, 0.3 * fh], 0.18 * fw);
        c = mix(c, [0.35, 0.22, 0.1], coverage(trunk));
        c = mix(c, [0.1, 0.35, 0.1], coverage(crown) * (0.8 + 0.2 * value_noise(p, 4.0, 9)));
        let path = capsule(p, [0.1 * fw, fh], [0.45 * fw, 0.6 * fh], 0.04 * fw);
        c = mix(c, [0.75, 0.65, 0.5], coverage(path));
        Rgb(c.map(to_byte))
    });
    let mut bytes = Vec::new();
    rgb.write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 85)).unwrap();
    let rgb = image::load_from_memory(&bytes).unwrap().into_rgb8();
    Photo { bytes, rgb }
}

/// The bundled `assets/drawing.jpg`: a waving figure drawn as an outline
/// with a face and buttons inside, on a 1024 x 768 sheet.
pub fn bundled_drawing() -> Drawing {
    let (width, height) = (1024, 768);
    let mut drawing = outline_figure(width, height);
    let scale = f64::from(height) / 560.0;
    let offset = [0.5 * f64::from(width) - 256.0 * scale, 20.0 * scale];
    let at = move |x: f64, y: f64| [offset[0] + x * scale, offset[1] + y * scale];
    let stroke = 3.0 * scale;
    for y in [255.0, 300.0, 345.0] {
        let (centre, radius) = (at(256.0, y), 6.0 * scale);
        drawing.pieces.push(Piece::filled(INK, 0.0, move |p| circle(p, centre, radius)));
    }
    // A belt, and hair: three strands on top of the head.
    drawing.pieces.push(Piece::stroke(0.5 * stroke, vec![at(166.0, 320.0), at(256.0, 332.0), at(346.0, 320.0)]));
    for (a, b) in [((236.0, 40.0), (220.0, 8.0)), ((256.0, 38.0), (258.0, 2.0)), ((276.0, 40.0), (296.0, 10.0))] {
        drawing.pieces.push(Piece::stroke(0.5 * stroke, vec![at(a.0, a.1), at(b.0, b.1)]));
    }
    drawing.name = "drawing";
    drawing
}
