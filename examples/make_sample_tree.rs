//! Generates a small synthetic point cloud of a broadleaf tree, resembling a
//! terrestrial laser scan, and writes it as a text `x y z` file.
//!
//! The file `data/sample_tree.xyz` shipped with this crate is produced by this
//! program, so no third-party scan data is distributed:
//!
//! ```text
//! cargo run --release --no-default-features --example make_sample_tree -- data/sample_tree.xyz
//! ```
//!
//! What is generated (all in metres, fully deterministic from a fixed seed,
//! using a self-contained splitmix64 generator, no dependencies):
//!
//! * a trunk: points on the surface of a slightly tapering, slightly leaning
//!   cylinder of about 0.15 m radius from 0 to 3 m, with a small root flare
//!   and some bark roughness;
//! * a central leader and a few main branches: points on thin tapering tubes
//!   along curved (cubic Bézier) paths going upward and outward, plus a few
//!   short side twigs;
//! * a crown of foliage: clusters of leaves (each leaf a small disc of points)
//!   scattered in an irregular, lumpy ellipsoidal volume about 6 m wide and
//!   5 m tall, with a deep notch on one side and a shallower dent near the
//!   top on another side. Clusters are much denser near the outside of the
//!   crown than inside it, as occlusion makes them in a real scan.
//!
//! About 20,000 points are written. Scanner noise of a few millimetres is
//! added, coordinates are rounded to 1 mm (a common scanner export
//! precision) and exact duplicates after rounding are dropped. The whole tree
//! is offset so that z starts at 0 and the x/y extent is centred on 0. The
//! first line of the output is the header `x y z`.
//!
//! Usage: `make_sample_tree [OUTPUT]` (default output `data/sample_tree.xyz`).

use std::collections::HashSet;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::ops::{Add, Mul, Neg, Sub};

/// Fixed seed: the output must be identical on every run.
const SEED: u64 = 0x5EED_7EE5_C0FF_EE01;
/// Approximate total number of points to generate (before duplicate removal).
const TARGET_POINTS: usize = 20_000;
/// Height of the clear trunk below the first branches.
const TRUNK_HEIGHT: f64 = 3.0;
/// Standard deviation of the simulated range noise on solid surfaces.
const SURFACE_NOISE: f64 = 0.002;

// ---------------------------------------------------------------------------
// Random numbers
// ---------------------------------------------------------------------------

/// splitmix64 (Steele, Lea & Flood 2014): small, fast and good enough here.
struct Rng {
    state: u64,
}

impl Rng {
    fn new(seed: u64) -> Self {
        Rng { state: seed }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in [lo, hi] (inclusive).
    fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }

    /// Standard normal deviate (Box-Muller).
    fn gauss(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // in (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Isotropic gaussian vector with standard deviation `sd` per axis.
    fn gauss_vec(&mut self, sd: f64) -> V3 {
        V3::new(self.gauss(), self.gauss(), self.gauss()) * sd
    }

    /// Uniformly distributed unit vector.
    fn unit(&mut self) -> V3 {
        loop {
            let v = self.gauss_vec(1.0);
            let n = v.norm();
            if n > 1e-9 {
                return v * (1.0 / n);
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Minimal 3D vector
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct V3 {
    x: f64,
    y: f64,
    z: f64,
}

impl V3 {
    const fn new(x: f64, y: f64, z: f64) -> Self {
        V3 { x, y, z }
    }

    fn dot(self, o: V3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    fn cross(self, o: V3) -> V3 {
        V3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }

    fn normalized(self) -> V3 {
        self * (1.0 / self.norm())
    }

    /// Component-wise product.
    fn hadamard(self, o: V3) -> V3 {
        V3::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }

    /// Two unit vectors completing `self` (assumed unit) to an orthonormal
    /// frame.
    fn frame(self) -> (V3, V3) {
        let helper = if self.z.abs() < 0.9 {
            V3::new(0.0, 0.0, 1.0)
        } else {
            V3::new(1.0, 0.0, 0.0)
        };
        let n = self.cross(helper).normalized();
        let b = self.cross(n);
        (n, b)
    }
}

impl Add for V3 {
    type Output = V3;
    fn add(self, o: V3) -> V3 {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for V3 {
    type Output = V3;
    fn sub(self, o: V3) -> V3 {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Mul<f64> for V3 {
    type Output = V3;
    fn mul(self, s: f64) -> V3 {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
}

impl Neg for V3 {
    type Output = V3;
    fn neg(self) -> V3 {
        V3::new(-self.x, -self.y, -self.z)
    }
}

// ---------------------------------------------------------------------------
// Trunk
// ---------------------------------------------------------------------------

/// Centre of the (leaning, slightly curved) trunk axis at height `z`.
fn trunk_axis(z: f64) -> V3 {
    V3::new(0.05 * z + 0.008 * z * z, 0.025 * z, z)
}

/// Trunk radius at height `z`: gentle taper plus a root flare near the ground.
fn trunk_radius(z: f64) -> f64 {
    0.15 * (1.0 - 0.12 * z / TRUNK_HEIGHT) + 0.05 * (-z / 0.25).exp()
}

fn trunk(rng: &mut Rng, n: usize, out: &mut Vec<V3>) {
    for _ in 0..n {
        let z = rng.range(0.0, TRUNK_HEIGHT);
        let theta = rng.range(0.0, std::f64::consts::TAU);
        // Bark ridges and random roughness.
        let r =
            trunk_radius(z) + 0.004 * (13.0 * theta + 1.7 * z).sin() + SURFACE_NOISE * rng.gauss();
        let p = trunk_axis(z) + V3::new(r * theta.cos(), r * theta.sin(), 0.0);
        out.push(p + rng.gauss_vec(SURFACE_NOISE * 0.5));
    }
}

/// Whether `p` lies inside the solid trunk (used to hide branch bases).
fn inside_trunk(p: V3) -> bool {
    if p.z < 0.0 || p.z > TRUNK_HEIGHT + 0.05 {
        return false;
    }
    let a = trunk_axis(p.z);
    let (dx, dy) = (p.x - a.x, p.y - a.y);
    (dx * dx + dy * dy).sqrt() < trunk_radius(p.z.min(TRUNK_HEIGHT)) - 0.005
}

// ---------------------------------------------------------------------------
// Branches: tapering tubes along cubic Bézier curves
// ---------------------------------------------------------------------------

struct Branch {
    ctrl: [V3; 4],
    r_start: f64,
    r_end: f64,
}

impl Branch {
    fn point(&self, t: f64) -> V3 {
        let [p0, p1, p2, p3] = self.ctrl;
        let s = 1.0 - t;
        p0 * (s * s * s) + p1 * (3.0 * s * s * t) + p2 * (3.0 * s * t * t) + p3 * (t * t * t)
    }

    fn tangent(&self, t: f64) -> V3 {
        let [p0, p1, p2, p3] = self.ctrl;
        let s = 1.0 - t;
        ((p1 - p0) * (3.0 * s * s) + (p2 - p1) * (6.0 * s * t) + (p3 - p2) * (3.0 * t * t))
            .normalized()
    }

    /// Samples `density` points per square metre of tube surface. Points
    /// inside the crown are thinned (occluded by foliage) with probability
    /// `1 - keep_in_crown`.
    fn sample(&self, rng: &mut Rng, density: f64, keep_in_crown: f64, out: &mut Vec<V3>) {
        // Arc-length table so that points are uniform along the curve.
        const STEPS: usize = 64;
        let mut cum = Vec::with_capacity(STEPS + 1);
        cum.push(0.0);
        let mut prev = self.point(0.0);
        for i in 1..=STEPS {
            let p = self.point(i as f64 / STEPS as f64);
            let last = cum[cum.len() - 1];
            cum.push(last + (p - prev).norm());
            prev = p;
        }
        let length = cum[STEPS];
        let mean_r = 0.5 * (self.r_start + self.r_end);
        let area = std::f64::consts::TAU * mean_r * length;
        let n = (area * density).round() as usize;
        for _ in 0..n {
            let target = rng.uniform() * length;
            let i = cum.partition_point(|&c| c < target).clamp(1, STEPS);
            let frac = (target - cum[i - 1]) / (cum[i] - cum[i - 1]).max(1e-12);
            let t = (i as f64 - 1.0 + frac) / STEPS as f64;
            let c = self.point(t);
            let (nv, bv) = self.tangent(t).frame();
            let theta = rng.range(0.0, std::f64::consts::TAU);
            let r = self.r_start + (self.r_end - self.r_start) * t + SURFACE_NOISE * rng.gauss();
            let p = c + (nv * theta.cos() + bv * theta.sin()) * r;
            if inside_trunk(p) {
                continue;
            }
            if p.z > TRUNK_HEIGHT + 0.3 && rng.uniform() > keep_in_crown {
                continue;
            }
            out.push(p + rng.gauss_vec(SURFACE_NOISE * 0.5));
        }
    }
}

/// Builds the central leader, the main branches and a few side twigs.
fn branches(rng: &mut Rng) -> Vec<Branch> {
    let mut list = Vec::new();
    let top = trunk_axis(TRUNK_HEIGHT);
    let trunk_dir = (trunk_axis(TRUNK_HEIGHT) - trunk_axis(TRUNK_HEIGHT - 0.1)).normalized();

    // Central leader, continuing the trunk up into the crown.
    list.push(Branch {
        ctrl: [
            top - trunk_dir * 0.1,
            top + trunk_dir * 1.0,
            top + V3::new(0.25, -0.1, 2.0),
            top + V3::new(0.1, -0.3, 3.4),
        ],
        r_start: 0.11,
        r_end: 0.03,
    });

    // Main scaffold branches, roughly evenly spread in azimuth.
    let n_main = 5;
    let mut mains = Vec::new();
    for k in 0..n_main {
        let az = std::f64::consts::TAU * (k as f64 + rng.range(-0.2, 0.2)) / n_main as f64 + 0.4;
        let out_dir = V3::new(az.cos(), az.sin(), 0.0);
        let side = V3::new(-az.sin(), az.cos(), 0.0);
        let h0 = rng.range(2.3, 2.95);
        let p0 = trunk_axis(h0);
        let reach = rng.range(1.5, 2.2);
        let rise = rng.range(2.0, 3.0);
        let wiggle = rng.range(-0.4, 0.4);
        let b = Branch {
            ctrl: [
                p0,
                p0 + out_dir * 0.45 + V3::new(0.0, 0.0, 0.35),
                p0 + out_dir * (0.8 * reach) + side * wiggle + V3::new(0.0, 0.0, 0.45 * rise),
                p0 + out_dir * reach + side * (0.5 * wiggle) + V3::new(0.0, 0.0, rise),
            ],
            r_start: rng.range(0.065, 0.08),
            r_end: 0.02,
        };
        mains.push(b);
    }

    // Short side twigs springing from the main branches.
    let mut twigs = Vec::new();
    for main in &mains {
        for _ in 0..3 {
            let t = rng.range(0.35, 0.85);
            let start = main.point(t);
            let along = main.tangent(t);
            let dir = (along * 0.6 + rng.unit() + V3::new(0.0, 0.0, 0.5)).normalized();
            let len = rng.range(0.6, 1.1);
            let bend = rng.gauss_vec(0.12);
            twigs.push(Branch {
                ctrl: [
                    start,
                    start + dir * (0.35 * len),
                    start + dir * (0.7 * len) + bend,
                    start + dir * len + bend + V3::new(0.0, 0.0, 0.1),
                ],
                r_start: 0.02,
                r_end: 0.008,
            });
        }
    }

    list.extend(mains);
    list.extend(twigs);
    list
}

// ---------------------------------------------------------------------------
// Crown envelope and foliage
// ---------------------------------------------------------------------------

/// A gaussian bump (or dent, if `amp < 0`) on the sphere of directions.
struct Lump {
    dir: V3,
    amp: f64,
    width: f64,
}

/// The crown's irregular envelope: an ellipsoid in normalised coordinates
/// whose radius is modulated by lumps and two concavities.
struct Crown {
    centre: V3,
    semi_axes: V3,
    lumps: Vec<Lump>,
}

impl Crown {
    fn new(rng: &mut Rng) -> Self {
        let mut lumps = Vec::new();
        // Gentle random lumpiness.
        for _ in 0..10 {
            lumps.push(Lump {
                dir: rng.unit(),
                amp: rng.range(-0.16, 0.2),
                width: rng.range(0.1, 0.3),
            });
        }
        // A deep notch on one side (e.g. a branch lost, or a neighbour's
        // shade).
        lumps.push(Lump {
            dir: V3::new(0.95, -0.25, 0.1).normalized(),
            amp: -0.75,
            width: 0.12,
        });
        // A shallower, wider dent in the upper part of another side.
        lumps.push(Lump {
            dir: V3::new(-0.35, -0.75, 0.55).normalized(),
            amp: -0.4,
            width: 0.08,
        });
        let top = trunk_axis(TRUNK_HEIGHT);
        Crown {
            centre: V3::new(top.x + 0.1, top.y - 0.1, 5.55),
            semi_axes: V3::new(3.2, 2.95, 2.35),
            lumps,
        }
    }

    /// Envelope radius factor for unit direction `d` (normalised space).
    fn radius(&self, d: V3) -> f64 {
        let mut f = 1.0;
        for l in &self.lumps {
            f += l.amp * (-(1.0 - d.dot(l.dir)) / l.width).exp();
        }
        // Flatter underside, as on most open-grown broadleaf crowns.
        if d.z < 0.0 {
            f *= 1.0 - 0.22 * d.z * d.z;
        }
        f.max(0.15)
    }

    /// Normalised radial coordinate of `p`: < 1 inside the envelope.
    fn relative_depth(&self, p: V3) -> f64 {
        let inv = V3::new(
            1.0 / self.semi_axes.x,
            1.0 / self.semi_axes.y,
            1.0 / self.semi_axes.z,
        );
        let v = (p - self.centre).hadamard(inv);
        let rho = v.norm();
        if rho < 1e-9 {
            return 0.0;
        }
        rho / self.radius(v * (1.0 / rho))
    }

    /// A leaf-cluster centre, much more likely near the envelope than deep
    /// inside (the inner crown is occluded from the scanner).
    fn cluster_centre(&self, rng: &mut Rng) -> V3 {
        let d = rng.unit();
        let t = if rng.uniform() < 0.85 {
            // Strongly biased towards the outside (pdf ~ t^7).
            rng.uniform().powf(1.0 / 8.0)
        } else {
            // Uniform in volume, for some sparse inner foliage.
            0.2 + 0.8 * rng.uniform().powf(1.0 / 3.0)
        };
        let v = d * (0.97 * t * self.radius(d));
        self.centre + v.hadamard(self.semi_axes)
    }
}

/// Fills the crown with leaf clusters until `n` foliage points exist.
fn foliage(rng: &mut Rng, crown: &Crown, n: usize, out: &mut Vec<V3>) {
    let start = out.len();
    while out.len() - start < n {
        let centre = crown.cluster_centre(rng);
        let spread = rng.range(0.08, 0.18);
        let leaves = rng.int(5, 12);
        for _ in 0..leaves {
            let leaf_centre = centre + rng.gauss_vec(spread);
            // Leaves tend to face upward.
            let normal = (rng.unit() + V3::new(0.0, 0.0, 0.9)).normalized();
            let (e1, e2) = normal.frame();
            let leaf_r = rng.range(0.025, 0.045);
            let pts = rng.int(1, 5);
            for _ in 0..pts {
                let r = leaf_r * rng.uniform().sqrt();
                let phi = rng.range(0.0, std::f64::consts::TAU);
                let p = leaf_centre
                    + (e1 * phi.cos() + e2 * phi.sin()) * r
                    + normal * (0.003 * rng.gauss());
                // Keep the envelope (and its concavities) crisp.
                if crown.relative_depth(p) > 1.03 || p.z < TRUNK_HEIGHT - 0.2 {
                    continue;
                }
                if out.len() - start < n {
                    out.push(p);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Output
// ---------------------------------------------------------------------------

/// Formats an integer number of millimetres as metres with three decimals,
/// without ever printing `-0.000`.
fn fmt_mm(mm: i64, s: &mut String) {
    use std::fmt::Write as _;
    if mm < 0 {
        s.push('-');
    }
    let a = mm.unsigned_abs();
    let _ = write!(s, "{}.{:03}", a / 1000, a % 1000);
}

fn main() -> std::io::Result<()> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "data/sample_tree.xyz".to_string());

    let mut rng = Rng::new(SEED);
    let mut pts: Vec<V3> = Vec::with_capacity(TARGET_POINTS);

    trunk(&mut rng, 2_400, &mut pts);
    let n_trunk = pts.len();

    for b in branches(&mut rng) {
        b.sample(&mut rng, 650.0, 0.55, &mut pts);
    }
    let n_wood = pts.len();

    let crown = Crown::new(&mut rng);
    foliage(
        &mut rng,
        &crown,
        TARGET_POINTS.saturating_sub(n_wood),
        &mut pts,
    );

    // Offset: z starts at 0, x/y extent centred on 0.
    let (mut lo, mut hi) = (pts[0], pts[0]);
    for p in &pts {
        lo = V3::new(lo.x.min(p.x), lo.y.min(p.y), lo.z.min(p.z));
        hi = V3::new(hi.x.max(p.x), hi.y.max(p.y), hi.z.max(p.z));
    }
    let shift = -V3::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), lo.z);

    // Round to millimetres and drop exact duplicates, keeping first-seen order.
    let mut seen: HashSet<[i64; 3]> = HashSet::with_capacity(pts.len());
    let mut kept: Vec<[i64; 3]> = Vec::with_capacity(pts.len());
    for p in &pts {
        let q = *p + shift;
        let mm = [
            (q.x * 1000.0).round() as i64,
            (q.y * 1000.0).round() as i64,
            (q.z * 1000.0).round() as i64,
        ];
        if seen.insert(mm) {
            kept.push(mm);
        }
    }

    let mut w = BufWriter::new(File::create(&path)?);
    writeln!(w, "x y z")?;
    let mut line = String::with_capacity(32);
    for mm in &kept {
        line.clear();
        fmt_mm(mm[0], &mut line);
        line.push(' ');
        fmt_mm(mm[1], &mut line);
        line.push(' ');
        fmt_mm(mm[2], &mut line);
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    w.flush()?;

    let mut mn = [i64::MAX; 3];
    let mut mx = [i64::MIN; 3];
    for mm in &kept {
        for k in 0..3 {
            mn[k] = mn[k].min(mm[k]);
            mx[k] = mx[k].max(mm[k]);
        }
    }
    eprintln!(
        "wrote {} points to {} (trunk {}, branches {}, foliage {}, {} duplicates dropped)",
        kept.len(),
        path,
        n_trunk,
        n_wood - n_trunk,
        pts.len() - n_wood,
        pts.len() - kept.len()
    );
    eprintln!(
        "extent: x {:.3}..{:.3}  y {:.3}..{:.3}  z {:.3}..{:.3} m",
        mn[0] as f64 / 1000.0,
        mx[0] as f64 / 1000.0,
        mn[1] as f64 / 1000.0,
        mx[1] as f64 / 1000.0,
        mn[2] as f64 / 1000.0,
        mx[2] as f64 / 1000.0
    );
    Ok(())
}
