//! `morphkit face`: the 3D morphable face model — make a synthetic population, build a model,
//! inspect it, sample, project, learn and apply attribute directions.

use crate::failure::bad_input;
use crate::output::{check_not_input, write_atomic};
use anyhow::{Context, Result};
use clap::Subcommand;
use morphkit::face::attributes::{attribute_direction, AttributeDirection};
use morphkit::face::model_file::{encode_model, read_model};
use morphkit::face::synth::{face_file_name, labels_csv, Generator};
use morphkit::face::{BuildOptions, Coefficients, ComponentCount, FaceModel, Labels, ModelBuilder};
use morphkit::mesh::{encode_mesh, read_mesh, Mesh, MeshFormat, WriteOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The 3D morphable face model (Blanz & Vetter 1999): S = S̄ + Σ αᵢσᵢsᵢ, T = T̄ + Σ βᵢρᵢtᵢ.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face synth --count 200 --seed 1 -o faces/
  morphkit face build faces/ --variance 0.98 -o model.safetensors
  morphkit face info model.safetensors --plot variance.svg
  morphkit face sample model.safetensors --seed 3 --save-coeffs c.json -o face.ply
  morphkit face project model.safetensors faces/face_0007.ply --save-coeffs c7.json -o recon.ply
  morphkit face attribute model.safetensors --faces faces/ --labels faces/labels.csv --column smile -o smile.json
  morphkit face edit model.safetensors --coeffs c7.json --attribute smile.json --amount 2 -o smiling.ply
  morphkit face import-bfm model2019_bfm.h5 -o bfm.safetensors

Coefficients are in standard deviations (prior exp(-|α|²/2)); coefficient files are JSON
{\"shape\": [...], \"color\": [...]} (plus \"expression\": [...] for a model with an
expression basis, such as an imported Basel Face Model). The model file is safetensors (see the README).")]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Synth(SynthArgs),
    Build(BuildArgs),
    Info(InfoArgs),
    Sample(SampleArgs),
    Project(ProjectArgs),
    Attribute(AttributeArgs),
    Edit(EditArgs),
    Render(RenderArgs),
    ImportBfm(ImportBfmArgs),
}

/// Import a Basel Face Model 2017/2019 .h5 file (shape, colour and expression PCAs) as a
/// model file.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face import-bfm model2019_bfm.h5 -o bfm.safetensors
  morphkit face import-bfm model2017-1_face12_nomouth.h5 --units cm -o bfm_cm.safetensors

BFM coefficients are standard deviations like ours (statismo stores unit eigenvectors and
eigenvalues); the expression mean is folded into the shape mean.")]
struct ImportBfmArgs {
    /// The Basel Face Model file (.h5).
    input: PathBuf,
    /// The length unit of the imported model: mm (the BFM's own), cm (like the synthetic
    /// faces) or m.
    #[arg(long, default_value = "mm", value_parser = ["mm", "cm", "m"])]
    units: String,
    /// Output model file (.safetensors).
    #[arg(short, long, value_name = "MODEL")]
    output: PathBuf,
}

/// Render a face of the model — the mean face, a random one, or given coefficients — with
/// the camera and light options of `morphkit render`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face render model.safetensors -o mean.png
  morphkit face render model.safetensors --sigma 1 --seed 7 --yaw 25 --light 1,1,1 --shadows -o face.png
  morphkit face render model.safetensors --coeffs c.json --supersample 3 -o fit.png")]
struct RenderArgs {
    model: PathBuf,
    /// Random seed for the coefficients.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Standard deviation of the random coefficients (0, the default: the mean face).
    #[arg(long, default_value_t = 0.0)]
    sigma: f64,
    /// Render the face with these coefficients.
    #[arg(long, value_name = "C.json", conflicts_with_all = ["seed", "sigma"])]
    coeffs: Option<PathBuf>,
    /// Output image; its extension chooses the format.
    #[arg(short, long = "output", value_name = "FACE.png")]
    output: PathBuf,
    #[command(flatten)]
    view: crate::render::View,
}

/// Write a synthetic population of registered faces (binary PLY with vertex colours) and
/// labels.csv. The faces are synthetic: MediaPipe's canonical face, subdivided, deformed by
/// smooth random bumps and painted.
#[derive(clap::Args)]
struct SynthArgs {
    /// Number of faces.
    #[arg(long, default_value_t = 200)]
    count: usize,
    /// Random seed (the population is deterministic given it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Subdivision levels of the 468-vertex canonical face (3: 28 881 vertices; 4: 115k).
    #[arg(long, default_value_t = 3)]
    subdivisions: u32,
    /// Output folder (created if needed).
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
}

/// Build a model from registered meshes (same vertices and triangles).
#[derive(clap::Args)]
struct BuildArgs {
    /// Mesh files, or folders whose .ply/.obj/.off/.stl files are all used (sorted by name).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Align the shapes by similarity Procrustes first (the default).
    #[arg(long, overrides_with = "no_align")]
    align: bool,
    /// Do not align the shapes.
    #[arg(long)]
    no_align: bool,
    /// Keep the first K components (shape and colour).
    #[arg(long, value_name = "K", conflicts_with = "variance")]
    components: Option<usize>,
    /// Keep the fewest components explaining this fraction of the variance (e.g. 0.98).
    /// Without --components or --variance, every component is kept (at most m − 1).
    #[arg(long, value_name = "FRACTION")]
    variance: Option<f64>,
    /// Vertices 0..N are the model's landmarks (default: 468, MediaPipe's ids, if the
    /// meshes have that many vertices; 0 for none).
    #[arg(long, value_name = "N")]
    landmarks: Option<u32>,
    /// The length unit recorded in the model.
    #[arg(long, default_value = "cm")]
    units: String,
    /// Output model file (.safetensors).
    #[arg(short, long, value_name = "MODEL")]
    output: PathBuf,
}

/// Print a model's summary; optionally plot its variance-explained curve.
#[derive(clap::Args)]
struct InfoArgs {
    model: PathBuf,
    /// Write the cumulative variance explained as an SVG.
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
}

/// Write a face: random from the prior, or from a coefficient file.
#[derive(clap::Args)]
struct SampleArgs {
    model: PathBuf,
    /// Random seed for the coefficients.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Standard deviation of the random coefficients (0: the mean face).
    #[arg(long, default_value_t = 1.0)]
    sigma: f64,
    /// Use these coefficients instead of random ones.
    #[arg(long, value_name = "C.json", conflicts_with_all = ["seed", "sigma"])]
    coeffs: Option<PathBuf>,
    /// Also write the coefficients used.
    #[arg(long, value_name = "C.json")]
    save_coeffs: Option<PathBuf>,
    /// Output mesh (.ply keeps the colours; .obj and .off too).
    #[arg(short, long, value_name = "FACE.ply")]
    output: PathBuf,
}

/// Project a registered mesh onto the model (least squares with the prior).
#[derive(clap::Args)]
struct ProjectArgs {
    model: PathBuf,
    face: PathBuf,
    /// Prior weight λ (units of σ², e.g. cm²): minimises ‖S(α) − S‖² + λ‖α‖². 0: plain
    /// least squares.
    #[arg(long, default_value_t = 0.0, value_name = "λ")]
    prior: f64,
    /// Write the coefficients.
    #[arg(long, value_name = "C.json", required = true)]
    save_coeffs: PathBuf,
    /// Also write the reconstruction (in the input's frame).
    #[arg(short, long, value_name = "RECON.ply")]
    output: Option<PathBuf>,
}

/// Learn an attribute direction ΔS, ΔT from labelled faces.
#[derive(clap::Args)]
struct AttributeArgs {
    model: PathBuf,
    /// Folder of the labelled faces (file names as in the labels file).
    #[arg(long, value_name = "DIR")]
    faces: PathBuf,
    /// Labels CSV: `file,NAME,…`, one line per face.
    #[arg(long, value_name = "L.csv")]
    labels: PathBuf,
    /// The label column to learn.
    #[arg(long, value_name = "NAME")]
    column: String,
    /// Output direction file (.json).
    #[arg(short, long, value_name = "DIR.json")]
    output: PathBuf,
}

/// Move a face along an attribute direction.
#[derive(clap::Args)]
struct EditArgs {
    model: PathBuf,
    /// The face's coefficients (default: the mean face).
    #[arg(long, value_name = "C.json")]
    coeffs: Option<PathBuf>,
    /// The direction file from `morphkit face attribute`.
    #[arg(long, value_name = "DIR.json")]
    attribute: PathBuf,
    /// How far, in label units (negative: towards lower labels).
    #[arg(long, allow_hyphen_values = true)]
    amount: f64,
    /// Also write the edited coefficients.
    #[arg(long, value_name = "C.json")]
    save_coeffs: Option<PathBuf>,
    #[arg(short, long, value_name = "FACE.ply")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    match args.command {
        Command::Synth(a) => synth(a),
        Command::Build(a) => build(a),
        Command::Info(a) => info(a),
        Command::Sample(a) => sample(a),
        Command::Project(a) => project(a),
        Command::Attribute(a) => attribute(a),
        Command::Edit(a) => edit(a),
        Command::Render(a) => render_face(a),
        Command::ImportBfm(a) => import_bfm(a),
    }
}

fn import_bfm(a: ImportBfmArgs) -> Result<()> {
    check_not_input(&a.output, &[&a.input])?;
    let t = Instant::now();
    let m = morphkit::face::bfm::import_bfm(&a.input, &a.units).map_err(morphkit::Error::from)?;
    let read = t.elapsed().as_secs_f64();
    let bytes = encode_model(&m);
    write_atomic(&a.output, &bytes)?;
    say!(
        "wrote {} ({} MB) from {} in {:.2} s",
        a.output.display(),
        bytes.len() / 1_000_000,
        a.input.display(),
        read
    );
    summary(&a.output, &m);
    Ok(())
}

fn mesh_format(path: &Path) -> Result<MeshFormat> {
    MeshFormat::from_path(path).ok_or_else(|| {
        bad_input(format!(
            "output '{}': unknown mesh extension; expected .ply, .obj, .off or .stl",
            path.display()
        ))
    })
}

fn write_mesh_file(mesh: &Mesh, path: &Path) -> Result<()> {
    let encoded = encode_mesh(mesh, mesh_format(path)?, &WriteOptions::default())
        .map_err(morphkit::Error::from)?;
    for w in &encoded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    write_atomic(path, &encoded.bytes)
}

fn load_model(path: &Path) -> Result<FaceModel> {
    Ok(read_model(path).map_err(morphkit::Error::from)?)
}

fn load_mesh(path: &Path) -> Result<Mesh> {
    Ok(read_mesh(path).map_err(morphkit::Error::from)?)
}

fn load_coeffs(path: &Path) -> Result<Coefficients> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("{}: cannot read: {e}", path.display())))?;
    Ok(Coefficients::from_json(&text, &path.display().to_string())
        .map_err(morphkit::Error::from)?)
}

fn synth(a: SynthArgs) -> Result<()> {
    if a.count == 0 {
        return Err(bad_input("--count must be at least 1"));
    }
    if a.subdivisions > 5 {
        return Err(bad_input(format!(
            "--subdivisions {} is too many (at most 5: 462k vertices)",
            a.subdivisions
        )));
    }
    let t = Instant::now();
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("cannot create '{}'", a.output.display()))?;
    let g = Generator::new(a.subdivisions);
    let mut names = Vec::with_capacity(a.count);
    let mut labels = Vec::with_capacity(a.count);
    // In batches, so that memory stays bounded for big populations.
    for start in (0..a.count).step_by(32) {
        let end = (start + 32).min(a.count);
        let faces: Vec<_> = (start..end)
            .map(|i| (i, g.face(a.seed, i as u64)))
            .collect();
        for (i, f) in faces {
            let name = face_file_name(i);
            write_mesh_file(&f.mesh, &a.output.join(&name))?;
            names.push(name);
            labels.push(f.labels);
        }
    }
    write_atomic(
        &a.output.join("labels.csv"),
        labels_csv(&names, &labels).as_bytes(),
    )?;
    say!(
        "wrote {} synthetic faces ({} vertices, {} triangles each) and labels.csv to {} in {:.2} s",
        a.count,
        g.num_vertices(),
        g.triangles().len(),
        a.output.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The mesh files of a folder, sorted by name.
fn mesh_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| bad_input(format!("{}: cannot read the folder: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && MeshFormat::from_path(p).is_some())
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(bad_input(format!(
            "{}: no mesh files (.ply, .obj, .off, .stl) in the folder",
            dir.display()
        )));
    }
    Ok(files)
}

fn build(a: BuildArgs) -> Result<()> {
    let t = Instant::now();
    let mut files = Vec::new();
    for input in &a.inputs {
        if input.is_dir() {
            files.extend(mesh_files(input)?);
        } else {
            files.push(input.clone());
        }
    }
    let inputs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    check_not_input(&a.output, &inputs)?;
    let components = match (a.components, a.variance) {
        (Some(k), _) => ComponentCount::Fixed(k),
        (None, Some(f)) => ComponentCount::Variance(f),
        (None, None) => ComponentCount::All,
    };
    let mut options = BuildOptions {
        align: !a.no_align,
        components,
        units: a.units.clone(),
        ..Default::default()
    };
    let mut builder: Option<ModelBuilder> = None;
    for f in &files {
        let mesh = load_mesh(f)?;
        let b = builder.get_or_insert_with(|| {
            let n = mesh.positions.len() as u32;
            let l = a.landmarks.unwrap_or(if n >= 468 { 468 } else { 0 });
            options.landmarks = (0..l).collect();
            ModelBuilder::new(options.clone())
        });
        b.add(mesh, &f.display().to_string())
            .map_err(morphkit::Error::from)?;
    }
    let builder = builder.ok_or_else(|| bad_input("no faces given"))?;
    let read = t.elapsed().as_secs_f64();
    let model = builder.finish().map_err(morphkit::Error::from)?;
    let built = t.elapsed().as_secs_f64() - read;
    let bytes = encode_model(&model);
    write_atomic(&a.output, &bytes)?;
    say!(
        "wrote {}: {} faces, {} vertices, {} shape and {} colour components ({:.1} % and {:.1} % of the variance), {} MB; read {:.2} s, built {:.2} s",
        a.output.display(),
        files.len(),
        model.num_vertices(),
        model.shape.num_components(),
        model.color.num_components(),
        100.0 * model.shape.variance_explained().last().unwrap_or(&0.0),
        100.0 * model.color.variance_explained().last().unwrap_or(&0.0),
        bytes.len() / 1_000_000,
        read,
        built
    );
    Ok(())
}

/// The summary that `face info` prints (and `face import-bfm` after writing).
fn summary(path: &Path, m: &FaceModel) {
    say!("{}", path.display());
    say!("  vertices      {}", m.num_vertices());
    say!("  triangles     {}", m.triangles.len());
    say!("  landmarks     {}", m.landmarks.len());
    say!("  units         {}", m.units);
    say!("  aligned       {}", m.is_aligned());
    say!("  training set  {} faces", m.training_files.len());
    if !m.source.is_empty() {
        say!("  source        {}", m.source);
    }
    let mut parts = vec![("shape", &m.shape), ("colour", &m.color)];
    if m.has_expression() {
        parts.push(("expression", &m.expression));
    }
    for (name, p) in parts {
        let ve = p.variance_explained();
        let at = |k: usize| {
            ve.get(k.min(ve.len()).saturating_sub(1))
                .copied()
                .unwrap_or(0.0)
                * 100.0
        };
        say!(
            "  {name:<10} {} components, σ₁ = {:.4}, total variance {:.4}; explained by 1/5/10/all: {:.1} % / {:.1} % / {:.1} % / {:.1} %",
            p.num_components(),
            p.sigma.first().unwrap_or(&0.0),
            p.total_variance,
            at(1),
            at(5),
            at(10),
            at(ve.len())
        );
    }
}

fn info(a: InfoArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    summary(&a.model, &m);
    if let Some(plot) = &a.plot {
        check_not_input(plot, &[&a.model])?;
        write_atomic(plot, variance_svg(&m).as_bytes())?;
        say!("wrote {}", plot.display());
    }
    Ok(())
}

/// The cumulative variance explained by the first k components, shape and colour.
fn variance_svg(m: &FaceModel) -> String {
    let (w, h, left, right, top, bottom) = (640.0, 400.0, 60.0, 20.0, 30.0, 50.0);
    let k = m
        .shape
        .num_components()
        .max(m.color.num_components())
        .max(1) as f64;
    let x = |i: f64| left + (w - left - right) * (i / k);
    let y = |v: f64| top + (h - top - bottom) * (1.0 - v);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for t in 0..=10 {
        let v = t as f64 / 10.0;
        let (x2, yv, tx, ty, pct) = (w - right, y(v), left - 6.0, y(v) + 4.0, t * 10);
        s += &format!(
            "<line x1=\"{left}\" x2=\"{x2}\" y1=\"{yv:.1}\" y2=\"{yv:.1}\" stroke=\"#ddd\"/><text x=\"{tx}\" y=\"{ty:.1}\" text-anchor=\"end\">{pct}%</text>\n"
        );
    }
    s += &format!(
        "<line x1=\"{left}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/><text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">components k (of {})</text>\n",
        w - right,
        y(0.0),
        y(0.0),
        (left + w - right) / 2.0,
        h - 12.0,
        k
    );
    s += &format!(
        "<text x=\"{left}\" y=\"18\">variance explained by the first k components</text>\n"
    );
    let step = ((k / 5.0).ceil() as usize).max(1);
    for i in (0..=k as usize).step_by(step) {
        let (tx, ty) = (x(i as f64), y(0.0) + 16.0);
        s += &format!("<text x=\"{tx:.1}\" y=\"{ty:.1}\" text-anchor=\"middle\">{i}</text>\n");
    }
    for (p, colour, label, row) in [
        (&m.shape, "#1f77b4", "shape", 0.0),
        (&m.color, "#d62728", "colour", 1.0),
    ] {
        let mut pts = format!("{:.1},{:.1}", x(0.0), y(0.0));
        for (i, v) in p.variance_explained().iter().enumerate() {
            pts += &format!(" {:.1},{:.1}", x(i as f64 + 1.0), y(*v));
        }
        s += &format!(
            "<polyline points=\"{pts}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>\n"
        );
        s += &format!(
            "<text x=\"{}\" y=\"{:.1}\" fill=\"{colour}\" text-anchor=\"end\">{label} ({} components)</text>\n",
            w - right - 6.0,
            y(0.0) - 10.0 - 16.0 * row,
            p.num_components()
        );
    }
    s + "</svg>\n"
}

/// The checks `face sample` and `face render` share: the output overwrites neither the model
/// nor the coefficients file, and `--sigma` is a finite number ≥ 0. Returns the input files.
fn check_face_inputs<'a>(
    output: &Path,
    model: &'a Path,
    coeffs: Option<&'a Path>,
    sigma: f64,
) -> Result<Vec<&'a Path>> {
    let mut inputs: Vec<&Path> = vec![model];
    inputs.extend(coeffs);
    check_not_input(output, &inputs)?;
    if !sigma.is_finite() || sigma < 0.0 {
        return Err(bad_input(format!("--sigma {sigma} must be finite and ≥ 0")));
    }
    Ok(inputs)
}

/// The coefficients of `--coeffs`, or random ones from the prior scaled by `sigma`.
fn coefficients(
    m: &FaceModel,
    coeffs: Option<&Path>,
    seed: u64,
    sigma: f64,
) -> Result<Coefficients> {
    Ok(match coeffs {
        Some(p) => load_coeffs(p)?,
        None => m.sample(seed, sigma),
    })
}

fn render_face(a: RenderArgs) -> Result<()> {
    let prepared = a.view.prepare()?;
    morphkit::raster::io::output_format(&a.output)?;
    check_face_inputs(&a.output, &a.model, a.coeffs.as_deref(), a.sigma)?;
    let m = load_model(&a.model)?;
    let c = coefficients(&m, a.coeffs.as_deref(), a.seed, a.sigma)?;
    let face = m.instance(&c).map_err(morphkit::Error::from)?;
    crate::render::render_to_file(
        &face,
        &a.model.display().to_string(),
        &a.view,
        &prepared,
        &a.output,
    )
}

fn sample(a: SampleArgs) -> Result<()> {
    let t = Instant::now();
    let m = load_model(&a.model)?;
    let loaded = t.elapsed().as_secs_f64();
    let inputs = check_face_inputs(&a.output, &a.model, a.coeffs.as_deref(), a.sigma)?;
    let c = coefficients(&m, a.coeffs.as_deref(), a.seed, a.sigma)?;
    let t1 = Instant::now();
    let face = m.instance(&c).map_err(morphkit::Error::from)?;
    write_mesh_file(&face, &a.output)?;
    let made = t1.elapsed().as_secs_f64();
    if let Some(p) = &a.save_coeffs {
        check_not_input(p, &inputs)?;
        write_atomic(p, c.to_json().as_bytes())?;
    }
    say!(
        "wrote {}: {} vertices (model read in {:.3} s, face made and written in {:.3} s)",
        a.output.display(),
        face.positions.len(),
        loaded,
        made
    );
    Ok(())
}

fn project(a: ProjectArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let inputs: Vec<&Path> = vec![&a.model, &a.face];
    check_not_input(&a.save_coeffs, &inputs)?;
    let mesh = load_mesh(&a.face)?;
    m.check_registered(&mesh, &a.face.display().to_string())
        .map_err(morphkit::Error::from)?;
    let p = m.project(&mesh, a.prior).map_err(morphkit::Error::from)?;
    write_atomic(&a.save_coeffs, p.coefficients.to_json().as_bytes())?;
    if let Some(o) = &a.output {
        check_not_input(o, &inputs)?;
        write_mesh_file(&p.reconstruction, o)?;
    }
    say!(
        "projected {}: rms vertex distance {:.6} {}, rms colour difference {:.6}; wrote {}",
        a.face.display(),
        p.rms_distance,
        m.units,
        p.rms_color,
        a.save_coeffs.display()
    );
    Ok(())
}

fn attribute(a: AttributeArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    check_not_input(&a.output, &[&a.model, &a.labels])?;
    let labels = Labels::read(&a.labels).map_err(morphkit::Error::from)?;
    let values = labels.column(&a.column).map_err(morphkit::Error::from)?;
    let mut faces = Vec::with_capacity(labels.rows.len());
    for (file, _) in &labels.rows {
        let path = a.faces.join(file);
        if !path.is_file() {
            return Err(bad_input(format!(
                "{}: face {file} is listed but {} does not exist",
                a.labels.display(),
                path.display()
            )));
        }
        let mesh = load_mesh(&path)?;
        m.check_registered(&mesh, &path.display().to_string())
            .map_err(morphkit::Error::from)?;
        faces.push(mesh);
    }
    let d = attribute_direction(&m, &faces, &values, &a.column).map_err(morphkit::Error::from)?;
    write_atomic(&a.output, d.to_json().as_bytes())?;
    let norm =
        |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / (v.len().max(1) / 3) as f64).sqrt();
    say!(
        "wrote {}: attribute {} from {} faces (label mean {:.4}, std {:.4}); rms ΔS {:.4} {} and rms ΔT {:.4} per vertex per label unit",
        a.output.display(),
        a.column,
        faces.len(),
        d.label_mean,
        d.label_std,
        norm(&d.shape),
        m.units,
        norm(&d.color)
    );
    Ok(())
}

fn edit(a: EditArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let mut inputs: Vec<&Path> = vec![&a.model, &a.attribute];
    if let Some(c) = &a.coeffs {
        inputs.push(c);
    }
    check_not_input(&a.output, &inputs)?;
    if !a.amount.is_finite() {
        return Err(bad_input(format!("--amount {} is not finite", a.amount)));
    }
    let c = match &a.coeffs {
        Some(p) => load_coeffs(p)?,
        None => m.mean_coefficients(),
    };
    let file = a.attribute.display().to_string();
    let text = std::fs::read_to_string(&a.attribute)
        .map_err(|e| bad_input(format!("{file}: cannot read: {e}")))?;
    let d = AttributeDirection::from_json(&text, &file).map_err(morphkit::Error::from)?;
    d.check(&m, &file).map_err(morphkit::Error::from)?;
    let (face, moved) = d.apply(&m, &c, a.amount).map_err(morphkit::Error::from)?;
    write_mesh_file(&face, &a.output)?;
    if let Some(p) = &a.save_coeffs {
        check_not_input(p, &inputs)?;
        write_atomic(p, moved.to_json().as_bytes())?;
    }
    say!(
        "wrote {}: {} moved by {} along {}",
        a.output.display(),
        a.coeffs
            .as_ref()
            .map_or("the mean face".into(), |p| p.display().to_string()),
        a.amount,
        d.attribute
    );
    Ok(())
}
