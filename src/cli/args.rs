//! The command line as typed, parsed by clap. `super::run` turns it into validated work.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Tree crown shape from a scanned point cloud: a closed, outward-oriented 2-manifold mesh by
/// alpha shapes over a 3D Delaunay triangulation.
#[derive(Debug, Parser)]
#[command(name = "crownshape", version, about, long_about = None)]
#[command(after_help = super::exit::HELP)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Reconstruct the crown mesh of a point cloud.
    Reconstruct(Box<ReconstructArgs>),
    /// Print the alpha interval [A, B] = [0.9 r_min, 1.1 r_max] of a point cloud.
    Interval(InputArgs),
    /// Triangulate a point cloud and print counts and time.
    Triangulate(TriangulateArgs),
    /// The alpha spectrum as a curve: at sampled critical values, validity, defects, faces,
    /// boundary points, components and volume.
    Spectrum(SpectrumArgs),
    /// A crown for every tree of a segmented plot (or of one file per tree): one table, a map
    /// layer and a mesh per tree.
    Forest(Box<ForestArgs>),
    /// Render crown meshes (and optionally their cloud's points) into a PNG: shaded, one or
    /// several views side by side, with a scale bar and, where colour means something, a colour
    /// bar.
    Render(RenderArgs),
    /// Time CGAL's Delaunay triangulation, CGAL's alpha shapes and crownshape end to end, side
    /// by side (medians of several runs; a markdown table on stdout).
    Bench(BenchArgs),
}

/// Triangulation backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// CGAL's Delaunay_triangulation_3.
    Cgal,
    /// The pure-Rust triangulator.
    Rust,
    /// The faster for the cloud's size: rust below 10,000 points, cgal from there.
    Auto,
}

/// Alpha search method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SearchArg {
    /// The smallest value of the alpha spectrum that meets the criterion.
    Exact,
    /// The paper's bisection over [A, B].
    Bisect,
}

/// How the crown is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// One alpha for the whole crown (see --search and --alpha).
    Global,
    /// Start at alpha0 and repair every defect where it is: a tighter crown, always a manifold.
    Local,
}

#[derive(Debug, Args)]
pub struct InputArgs {
    /// Point cloud: .xyz .txt .csv .asc (text), .ply, .las or .laz.
    pub input: PathBuf,
    /// Triangulation backend.
    #[arg(long, value_enum, default_value_t = BackendArg::Cgal)]
    pub backend: BackendArg,
    /// No progress or summary on stderr (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
    /// Worker threads (0: all cores). Results do not depend on it.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub threads: usize,
    /// Print each stage as a plain line on stderr as it starts (for logs; progress bars are
    /// drawn only on a terminal).
    #[arg(short, long, conflicts_with = "quiet")]
    pub verbose: bool,
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Resource limits, checked before the triangulation allocates (exit code 3 when exceeded).
#[derive(Debug, Args)]
pub struct LimitArgs {
    /// Refuse clouds of more than N points (0: no limit).
    #[arg(long, value_name = "N", default_value_t = crownshape::limits::DEFAULT_MAX_POINTS)]
    pub max_points: u64,
    /// Refuse runs whose estimated peak memory exceeds SIZE: bytes, or with a unit K, M, G, T
    /// (powers of 1024), e.g. 8G, 512M; 0: no limit. Default: the memory available now
    /// (MemAvailable in /proc/meminfo; no limit where that is unknown).
    #[arg(long, value_name = "SIZE", value_parser = crownshape::limits::parse_size)]
    pub max_memory: Option<u64>,
}

#[derive(Debug, Args)]
pub struct TriangulateArgs {
    #[command(flatten)]
    pub common: InputArgs,
    /// Write every finite tetrahedron as four 0-based input point indices (a duplicate point is
    /// named by its first occurrence), ascending within a line, lines sorted.
    #[arg(long, value_name = "FILE")]
    pub tets: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ReconstructArgs {
    #[command(flatten)]
    pub common: InputArgs,
    /// Output mesh (.ply, .obj or .off); default: INPUT's stem + ".crown.ply" in the current
    /// directory.
    #[arg(short, long, value_name = "MESH")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub method: MethodArgs,
    /// Write PLY as ASCII instead of binary.
    #[arg(long)]
    pub ascii: bool,
    /// Write a JSON report of the run.
    #[arg(long, value_name = "R.json")]
    pub report: Option<PathBuf>,
    /// Write the boundary points alone (.xyz/.txt/.csv/.asc or .ply).
    #[arg(long, value_name = "FILE")]
    pub boundary_points: Option<PathBuf>,
    #[command(flatten)]
    pub selection: SelectionArgs,
    /// Write the crown's horizontal projection (the union of its projected triangles) as a
    /// GeoJSON FeatureCollection, in the input's coordinates.
    #[arg(long, value_name = "FILE.geojson")]
    pub projection: Option<PathBuf>,
    /// Write N levels of detail, tight to coarse: the local method at alpha0 growing from its
    /// default to the global alpha, the coarsest the global crown. Into one glTF (MSFT_lod) when
    /// the output is .glb/.gltf, else as MESH's stem + ".lod0", ".lod1"... The report lists each.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=8))]
    pub lod: Option<u32>,
    #[command(flatten)]
    pub look: LookArgs,
}

/// How glTF meshes look.
#[derive(Debug, Args)]
pub struct LookArgs {
    /// glTF colour: alpha (a ramp over the local method's face alphas), height, uniform, or
    /// #RRGGBB [default: alpha for the local method, else a green].
    #[arg(long, value_name = "COLOUR", value_parser = parse_colouring)]
    pub colour: Option<crownshape::appearance::Colouring>,
    /// glTF opacity, 0 (invisible) to 1 (opaque); below 1 the material blends.
    #[arg(long, value_name = "A", default_value_t = 1.0, value_parser = parse_opacity)]
    pub opacity: f32,
}

pub fn parse_colouring(s: &str) -> Result<crownshape::appearance::Colouring, String> {
    s.parse()
        .map_err(|e: crownshape::appearance::ColouringParseError| e.to_string())
}

fn parse_opacity(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(a) if (0.0..=1.0).contains(&a) => Ok(a),
        _ => Err(format!("`{s}` is not an opacity from 0 to 1")),
    }
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Meshes (.ply, .obj, .off), drawn together in one scene.
    #[arg(required = true)]
    pub meshes: Vec<PathBuf>,
    /// The picture (.png).
    #[arg(short, long, value_name = "PICTURE.png")]
    pub output: PathBuf,
    /// A point cloud to draw over the meshes (any format `reconstruct` reads).
    #[arg(long, value_name = "CLOUD")]
    pub points: Option<PathBuf>,
    /// Views side by side: side, top, iso, or all (comma-separated for several).
    #[arg(long, value_name = "VIEW", default_value = "iso", value_parser = parse_views)]
    pub view: Views,
    /// The picture's size, legend strip included [default: 640 x 684 pixels a view].
    #[arg(long, value_name = "WxH", value_parser = parse_picture_size)]
    pub size: Option<(u32, u32)>,
    /// Colour: alpha (the local method's face alphas), height, uniform, or #RRGGBB [default:
    /// alpha where the meshes carry alphas, else a green].
    #[arg(long, value_name = "COLOUR", value_parser = parse_colouring)]
    pub colour: Option<crownshape::appearance::Colouring>,
    /// Samples per pixel along each axis, averaged (1: none).
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub supersample: u32,
    /// Each mesh in views of its own, side by side at one scale (to compare crowns), instead of
    /// all in one scene.
    #[arg(long)]
    pub apart: bool,
    /// No summary on stderr (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
}

/// The views of `--view`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Views(pub Vec<crownshape::render::View>);

fn parse_views(s: &str) -> Result<Views, String> {
    if s.eq_ignore_ascii_case("all") {
        return Ok(Views(crownshape::render::View::ALL.to_vec()));
    }
    s.split(',')
        .map(|v| v.trim().parse())
        .collect::<Result<_, _>>()
        .map(Views)
}

fn parse_picture_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("`{s}` is not a size WxH in pixels, e.g. 1200x800 (each 16 to 8192)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (16..=8192).contains(n))
    };
    Ok((side(w).ok_or_else(bad)?, side(h).ok_or_else(bad)?))
}

/// How the crown is found (both `reconstruct` and `forest`).
#[derive(Debug, Args)]
pub struct MethodArgs {
    /// Use this alpha (a radius, in the input's units) instead of searching.
    #[arg(long, value_name = "R", conflicts_with = "search")]
    pub alpha: Option<f64>,
    /// How to search for alpha.
    #[arg(long, value_enum, default_value_t = SearchArg::Exact)]
    pub search: SearchArg,
    /// Also require the crown to be one connected surface (global method).
    #[arg(long)]
    pub single_component: bool,
    /// Global: one alpha for the whole crown. Local: start from the cells interior at alpha0 and
    /// repair each defect locally; the faces carry their local alpha (PLY property "alpha").
    #[arg(long, value_enum, default_value_t = MethodArg::Global)]
    pub method: MethodArg,
    /// The local method's base radius (default: the larger of 4x the median nearest-neighbour
    /// spacing and the radius covering 99.99% of the points).
    #[arg(long, value_name = "R")]
    pub alpha0: Option<f64>,
    /// Local method: leave internal cavities open instead of filling them.
    #[arg(long)]
    pub keep_cavities: bool,
    /// Local method: keep every cell the repair added, even those the final crown no longer
    /// needs.
    #[arg(long)]
    pub no_shrink: bool,
    /// Local method: before repairing, take out start cells where that lowers the defect count
    /// (a little tighter, less stable under noise; see docs/LOCAL_ALPHA.md).
    #[arg(long)]
    pub carve: bool,
}

/// Which points make the crown (docs/METRICS.md).
#[derive(Debug, Args)]
pub struct SelectionArgs {
    /// Keep only the LAS/LAZ points of these classes (comma-separated class numbers).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        conflicts_with = "drop_classes"
    )]
    pub classes: Option<Vec<u8>>,
    /// Drop the LAS/LAZ points of these classes (comma-separated), or `none` to keep every
    /// point [default: 2,7,18: ground and noise].
    #[arg(long, value_name = "LIST|none", value_parser = parse_class_list)]
    pub drop_classes: Option<ClassList>,
    /// Drop the points below this z (the input's coordinates).
    #[arg(long, value_name = "Z", allow_negative_numbers = true)]
    pub z_min: Option<f64>,
    /// Drop the points above this z.
    #[arg(long, value_name = "Z", allow_negative_numbers = true)]
    pub z_max: Option<f64>,
    /// Where the crown starts: `auto` (from the vertical profile of the points), a height in
    /// metres above the ground (class-2 points under the tree, else its lowest point), or `none`.
    /// The points below it are the stem, left out of the crown.
    #[arg(long, value_name = "auto|H|none", default_value = "none", value_parser = parse_crown_base)]
    pub crown_base: crownshape::CrownBase,
    /// Remove statistical outliers first: points whose mean distance to their K nearest
    /// neighbours is over the mean by N standard deviations.
    #[arg(long)]
    pub outliers: bool,
    /// Outlier removal's neighbours K.
    #[arg(long, value_name = "K", default_value_t = crownshape::selection::outliers::DEFAULT_K, requires = "outliers")]
    pub outliers_k: usize,
    /// Outlier removal's standard deviations N.
    #[arg(long, value_name = "N", default_value_t = crownshape::selection::outliers::DEFAULT_SIGMAS, requires = "outliers")]
    pub outliers_sigmas: f64,
    /// Write the removed outliers (.xyz/.txt/.csv/.asc or .ply).
    #[arg(long, value_name = "FILE", requires = "outliers")]
    pub outliers_out: Option<PathBuf>,
}

/// A list of LAS classes given on the command line (`none`: the empty list).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClassList(pub Vec<u8>);

fn parse_class_list(s: &str) -> Result<ClassList, String> {
    if s.eq_ignore_ascii_case("none") {
        return Ok(ClassList(Vec::new()));
    }
    s.split(',')
        .map(|c| {
            c.trim()
                .parse::<u8>()
                .map_err(|_| format!("`{c}` is not a LAS class number (0-255)"))
        })
        .collect::<Result<_, _>>()
        .map(ClassList)
}

fn parse_crown_base(s: &str) -> Result<crownshape::CrownBase, String> {
    s.parse()
        .map_err(|e: crownshape::BadCrownBase| e.to_string())
}

#[derive(Debug, Args)]
pub struct SpectrumArgs {
    #[command(flatten)]
    pub common: InputArgs,
    /// Spectrum values to sample (log-spaced), besides the covering and the exact alpha.
    #[arg(long, value_name = "N", default_value_t = 60)]
    pub samples: usize,
    /// Also write the curve as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Judge validity with the single-component criterion too.
    #[arg(long)]
    pub single_component: bool,
    /// Also draw the curve (.png or .svg): validity bands along alpha, volume and boundary
    /// faces, the exact and the bisection alphas marked.
    #[arg(long, value_name = "PICTURE")]
    pub plot: Option<PathBuf>,
}

/// A part of `crownshape bench`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchPart {
    /// CGAL's bare Delaunay_triangulation_3.
    Delaunay,
    /// CGAL's Alpha_shape_3 (REGULARIZED) plus find_optimal_alpha(1).
    AlphaShape,
    /// crownshape end to end: read, triangulate, exact search, write.
    Crownshape,
    /// The local method's repair (alpha0, defects, repair, cavities, shrink) and its final
    /// manifold test, on a prepared triangulation.
    Local,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Point clouds to measure.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Runs per measurement (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Thread counts, comma separated (default: 1 and all cores; 0 means all cores).
    #[arg(long, value_delimiter = ',')]
    pub threads: Vec<usize>,
    /// Only these parts, comma separated (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub only: Vec<BenchPart>,
    /// crownshape backends, comma separated (default: cgal,rust).
    #[arg(long, value_delimiter = ',')]
    pub backends: Vec<String>,
    #[command(flatten)]
    pub limits: LimitArgs,
}

#[derive(Debug, Args)]
pub struct ForestArgs {
    /// Plots with a per-point tree id (LAS/LAZ extra bytes, point_source_id, user_data, or a
    /// text column), or one file per tree (its id: the file stem).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The output folder (created): crowns.csv, crowns.json, crowns.geojson, trees/<id>.ply.
    #[arg(short, long, value_name = "DIR", default_value = "crowns")]
    pub output: PathBuf,
    /// The attribute holding the tree id: a LAS extra-bytes name, point_source_id, user_data,
    /// or a text column's header name or 1-based number. Default: the first of treeID, tree_id,
    /// TreeID, final_segs, instance, PredInstance the plot has.
    #[arg(long, value_name = "NAME")]
    pub tree_id: Option<String>,
    /// The meshes' format; with glb or gltf, also one scene of every crown (crowns.glb or
    /// crowns.gltf), a node per tree named by its id.
    #[arg(long, value_enum, default_value_t = MeshFormatArg::Ply)]
    pub format: MeshFormatArg,
    /// Also draw a top view of the points with every crown's projection outlined and the
    /// failed trees crossed out (.png).
    #[arg(long, value_name = "PICTURE.png")]
    pub preview: Option<PathBuf>,
    /// Write into a folder that holds another run's outputs, replacing them.
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// Continue an interrupted run in the same folder: trees whose mesh and row are complete
    /// are kept, not recomputed.
    #[arg(long)]
    pub resume: bool,
    /// Triangulation backend for every tree (auto: by the tree's size; the same meshes).
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Worker threads (0: all cores). Results do not depend on it.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub threads: usize,
    /// No progress or summary on stderr (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
    /// A line on stderr per tree (for logs; the bar is drawn only on a terminal).
    #[arg(short, long, conflicts_with = "quiet")]
    pub verbose: bool,
    #[command(flatten)]
    pub method: MethodArgs,
    #[command(flatten)]
    pub selection: SelectionArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
    #[command(flatten)]
    pub look: LookArgs,
}

/// A mesh format for the forest's trees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MeshFormatArg {
    /// Binary PLY.
    Ply,
    /// Wavefront OBJ.
    Obj,
    /// OFF.
    Off,
    /// Binary glTF.
    Glb,
    /// glTF with a .bin beside it.
    Gltf,
}
