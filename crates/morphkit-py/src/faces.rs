//! The face model, attributes, landmarks and the fit to a photo.

use super::*;

/// A 3D morphable face model (shape, colour and expression PCAs over one mesh topology).
/// Coefficients are in standard deviations.
#[pyclass(module = "morphkit")]
pub(crate) struct FaceModel {
    pub(crate) inner: morphkit::face::FaceModel,
}

pub(crate) fn coefficients(
    shape: Option<Vec<f64>>,
    color: Option<Vec<f64>>,
    expression: Option<Vec<f64>>,
) -> morphkit::face::Coefficients {
    morphkit::face::Coefficients {
        shape: shape.unwrap_or_default(),
        color: color.unwrap_or_default(),
        expression: expression.unwrap_or_default(),
    }
}

pub(crate) fn coefficients_out<'py>(
    py: Python<'py>,
    c: &morphkit::face::Coefficients,
    d: &Bound<'py, PyDict>,
) -> PyResult<()> {
    d.set_item("shape", array_out(py, c.shape.clone(), &[c.shape.len()])?)?;
    d.set_item("color", array_out(py, c.color.clone(), &[c.color.len()])?)?;
    d.set_item(
        "expression",
        array_out(py, c.expression.clone(), &[c.expression.len()])?,
    )?;
    Ok(())
}

pub(crate) fn face_mesh(
    model: &morphkit::face::FaceModel,
    vertices: &Bound<'_, PyAny>,
    colors: Option<&Bound<'_, PyAny>>,
) -> PyResult<morphkit::mesh::Mesh> {
    let mut m =
        morphkit::mesh::Mesh::from_triangles(rows::<3>(vertices, "vertices")?, &model.triangles);
    if let Some(c) = colors {
        m.colors = colors_in(c, "colors")?;
    }
    Ok(m)
}

#[pymethods]
impl FaceModel {
    /// FaceModel.load(path): a model file (.safetensors, as `morphkit face build` writes).
    #[staticmethod]
    pub(crate) fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<FaceModel> {
        let inner = py
            .allow_threads(|| morphkit::face::model_file::read_model(&path))
            .map_err(input)?;
        Ok(FaceModel { inner })
    }

    #[getter]
    pub(crate) fn num_vertices(&self) -> usize {
        self.inner.num_vertices()
    }

    /// (shape, colour, expression) component counts.
    #[getter]
    pub(crate) fn num_components(&self) -> (usize, usize, usize) {
        (
            self.inner.shape.num_components(),
            self.inner.color.num_components(),
            self.inner.expression.num_components(),
        )
    }

    /// The triangles [m, 3] of every face.
    #[getter]
    pub(crate) fn triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        triangles_out(py, &self.inner.triangles)
    }

    /// The landmark vertex ids.
    #[getter]
    pub(crate) fn landmarks(&self) -> Vec<u32> {
        self.inner.landmarks.clone()
    }

    /// The length unit of the shapes ("cm" for the synthetic faces).
    #[getter]
    pub(crate) fn units(&self) -> String {
        self.inner.units.clone()
    }

    /// FaceModel.build(faces, triangles, colors=None, components=None, variance=None,
    /// landmarks=None, units="cm", align=True): a model from registered faces (Blanz &
    /// Vetter's shape and texture vectors): faces, a list of [n, 3] vertex arrays in
    /// correspondence (the same n, vertex i the same point of every face), sharing
    /// triangles [t, 3]; colors, a list of [n, 3] in [0, 1] (one per face) or None (then the
    /// colour model is flat). Aligned by similarity Procrustes first (align=False: as they
    /// are), then PCA of the shapes and colours: every component (at most m − 1), the first
    /// `components`, or the fewest explaining `variance` (0, 1] of the variance. landmarks:
    /// vertices 0..N are the model's landmarks (default 468, MediaPipe's, when the faces have
    /// that many vertices). progress(1) hears of each face taken in (checked and stored; the
    /// alignment and the PCA come after). As `morphkit face build`.
    #[staticmethod]
    #[pyo3(signature = (faces, triangles, colors = None, components = None, variance = None, landmarks = None, units = "cm", align = true, progress = None))]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn build(
        py: Python<'_>,
        faces: Vec<Bound<'_, PyAny>>,
        triangles: &Bound<'_, PyAny>,
        colors: Option<Vec<Bound<'_, PyAny>>>,
        components: Option<usize>,
        variance: Option<f64>,
        landmarks: Option<u32>,
        units: &str,
        align: bool,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<FaceModel> {
        use morphkit::face::build::{landmark_ids, BuildOptions, ModelBuilder};
        use morphkit::face::pca::ComponentCount;
        let components = match (components, variance) {
            (Some(_), Some(_)) => return Err(input("give components or variance, not both")),
            (Some(k), None) => ComponentCount::Fixed(k),
            (None, Some(f)) => ComponentCount::Variance(f),
            (None, None) => ComponentCount::All,
        };
        if let Some(c) = &colors {
            if c.len() != faces.len() {
                return Err(input(format!(
                    "{} faces but {} colour arrays; expected one per face",
                    faces.len(),
                    c.len()
                )));
            }
        }
        let tris = self::triangles(triangles, "triangles")?;
        let mut meshes = Vec::with_capacity(faces.len());
        for (k, f) in faces.iter().enumerate() {
            let mut m =
                morphkit::mesh::Mesh::from_triangles(rows::<3>(f, &format!("faces[{k}]"))?, &tris);
            if let Some(c) = &colors {
                m.colors = colors_in(&c[k], &format!("colors[{k}]"))?;
            }
            meshes.push(m);
        }
        let Some(first) = meshes.first() else {
            return Err(input("faces: the list is empty; expected registered faces"));
        };
        let options = BuildOptions {
            align,
            components,
            landmarks: landmark_ids(landmarks, first.positions.len()),
            units: units.to_string(),
            ..BuildOptions::default()
        };
        let cb = Callback::new(progress);
        let model = py.allow_threads(|| -> Result<_, morphkit::face::FaceError> {
            let mut b = ModelBuilder::new(options);
            for (k, m) in meshes.into_iter().enumerate() {
                b.add(m, &format!("faces[{k}]"))?;
                cb.add(1);
            }
            b.finish()
        });
        cb.finish()?;
        Ok(FaceModel {
            inner: model.map_err(input)?,
        })
    }

    /// FaceModel.import_bfm(path, units="mm"): a Basel Face Model 2017/2019 .h5 file (shape,
    /// colour and expression PCAs), in mm (its own unit), cm or m. As
    /// `morphkit face import-bfm`.
    #[staticmethod]
    #[pyo3(signature = (path, units = "mm"))]
    pub(crate) fn import_bfm(
        py: Python<'_>,
        path: std::path::PathBuf,
        units: &str,
    ) -> PyResult<FaceModel> {
        let inner = py
            .allow_threads(|| morphkit::face::bfm::import_bfm(&path, units))
            .map_err(input)?;
        Ok(FaceModel { inner })
    }

    /// edit(direction, amount, shape=None, color=None, expression=None) -> dict: the face
    /// of the coefficients (the mean face without them) moved `amount` label units along an
    /// attribute direction — the dict of `attribute_direction`, or the path of a direction
    /// file of `morphkit face attribute`. Returns "vertices", "colors" and the moved "shape",
    /// "color", "expression" coefficients. As `morphkit face edit`.
    #[pyo3(signature = (direction, amount, shape = None, color = None, expression = None))]
    pub(crate) fn edit<'py>(
        &self,
        py: Python<'py>,
        direction: &Bound<'py, PyAny>,
        amount: f64,
        shape: Option<Vec<f64>>,
        color: Option<Vec<f64>>,
        expression: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use morphkit::face::attributes::AttributeDirection;
        if !amount.is_finite() {
            return Err(input(format!("amount {amount} is not finite")));
        }
        let (d, name) = if let Ok(dict) = direction.downcast::<PyDict>() {
            let vector = |key: &str, needed: bool| -> PyResult<Vec<f64>> {
                let v = match dict.get_item(key)? {
                    Some(a) => f64_array(&a, key)?.as_slice().map_err(input)?.to_vec(),
                    None if needed => return Err(input(format!("direction: no \"{key}\""))),
                    None => Vec::new(),
                };
                match v.iter().position(|x| !x.is_finite()) {
                    Some(i) => Err(input(format!("direction: {key}[{i}] is not finite"))),
                    None => Ok(v),
                }
            };
            // Only the vectors move the face; the rest is kept as given, where it is.
            let item = |key: &str| dict.get_item(key).ok().flatten();
            let d = AttributeDirection {
                attribute: item("attribute")
                    .and_then(|v| v.extract().ok())
                    .unwrap_or_else(|| "attribute".to_string()),
                shape: vector("shape", true)?,
                color: vector("color", true)?,
                shape_coefficients: vector("shape_coefficients", true)?,
                color_coefficients: vector("color_coefficients", true)?,
                expression_coefficients: vector("expression_coefficients", false)?,
                label_mean: item("label_mean")
                    .and_then(|v| v.extract().ok())
                    .unwrap_or(f64::NAN),
                label_std: item("label_std")
                    .and_then(|v| v.extract().ok())
                    .unwrap_or(f64::NAN),
                faces: item("faces").and_then(|v| v.extract().ok()).unwrap_or(0),
            };
            (d, "direction".to_string())
        } else {
            let path: std::path::PathBuf = direction.extract().map_err(|_| {
                input("direction: expected the dict of attribute_direction or a direction file")
            })?;
            let file = path.display().to_string();
            let text = std::fs::read_to_string(&path)
                .map_err(|e| input(format!("{file}: cannot read: {e}")))?;
            (
                AttributeDirection::from_json(&text, &file).map_err(input)?,
                file,
            )
        };
        d.check(&self.inner, &name).map_err(input)?;
        let c = match (&shape, &color, &expression) {
            (None, None, None) => self.inner.mean_coefficients(),
            _ => coefficients(shape, color, expression),
        };
        let (face, moved) = py
            .allow_threads(|| d.apply(&self.inner, &c, amount))
            .map_err(input)?;
        let out = PyDict::new(py);
        out.set_item("vertices", rows_out(py, &face.positions)?)?;
        let colors: Vec<[f64; 3]> = face.colors.iter().map(|c| c.map(f64::from)).collect();
        out.set_item("colors", rows_out(py, &colors)?)?;
        coefficients_out(py, &moved, &out)?;
        Ok(out)
    }

    /// save(path): writes the model file (.safetensors, as `morphkit face build`), atomically.
    pub(crate) fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        py.allow_threads(|| {
            let bytes = morphkit::face::model_file::encode_model(&self.inner);
            morphkit::atomic_write::write_atomic(&path, &bytes)
        })
        .map_err(input)
    }

    /// sample(seed=0, sigma=1.0) -> dict: random coefficients αᵢ, βᵢ, γᵢ ~ N(0, sigma²)
    /// ("shape", "color", "expression" arrays), reproducible from the seed.
    #[pyo3(signature = (seed = 0, sigma = 1.0))]
    pub(crate) fn sample<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        sigma: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.sample(seed, sigma);
        let d = PyDict::new(py);
        coefficients_out(py, &c, &d)?;
        Ok(d)
    }

    /// instance(shape=None, color=None, expression=None) -> (vertices, colors): the face for
    /// the coefficients (missing ones are 0): vertices [n, 3] in model units, colours [n, 3]
    /// in [0, 1].
    #[pyo3(signature = (shape = None, color = None, expression = None))]
    pub(crate) fn instance<'py>(
        &self,
        py: Python<'py>,
        shape: Option<Vec<f64>>,
        color: Option<Vec<f64>>,
        expression: Option<Vec<f64>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let c = coefficients(shape, color, expression);
        let m = py
            .allow_threads(|| self.inner.instance(&c))
            .map_err(input)?;
        let cols: Vec<f64> = m.colors.iter().flatten().map(|&v| f64::from(v)).collect();
        let n = m.colors.len();
        Ok((rows_out(py, &m.positions)?, array_out(py, cols, &[n, 3])?))
    }

    /// project(vertices, colors=None, prior=0.0) -> dict: the coefficients of a registered
    /// face (the model's topology) by least squares with prior weight λ, with
    /// "reconstruction" [n, 3], "rms_distance" and "rms_color".
    #[pyo3(signature = (vertices, colors = None, prior = 0.0))]
    pub(crate) fn project<'py>(
        &self,
        py: Python<'py>,
        vertices: &Bound<'py, PyAny>,
        colors: Option<&Bound<'py, PyAny>>,
        prior: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mesh = face_mesh(&self.inner, vertices, colors)?;
        let p = py
            .allow_threads(|| self.inner.project(&mesh, prior))
            .map_err(input)?;
        let d = PyDict::new(py);
        coefficients_out(py, &p.coefficients, &d)?;
        d.set_item("reconstruction", rows_out(py, &p.reconstruction.positions)?)?;
        d.set_item("rms_distance", p.rms_distance)?;
        d.set_item("rms_color", p.rms_color)?;
        Ok(d)
    }
}

/// The direction of an attribute (one label per face) in the model: faces is a list of
/// vertex arrays [n, 3] (or (vertices, colors) pairs) registered to the model. Returns
/// "shape" ΔS and "color" ΔT per label unit, "shape_coefficients", "color_coefficients",
/// "expression_coefficients", "label_mean", "label_std", "faces". As
/// `morphkit face attribute`.
#[pyfunction]
#[pyo3(signature = (model, faces, labels, attribute = "attribute"))]
pub(crate) fn attribute_direction<'py>(
    py: Python<'py>,
    model: &FaceModel,
    faces: &Bound<'py, PyList>,
    labels: Vec<f64>,
    attribute: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let meshes = faces
        .iter()
        .map(|f| match f.extract::<(Bound<PyAny>, Bound<PyAny>)>() {
            Ok((v, c)) => face_mesh(&model.inner, &v, Some(&c)),
            Err(_) => face_mesh(&model.inner, &f, None),
        })
        .collect::<PyResult<Vec<_>>>()?;
    let a = py
        .allow_threads(|| {
            morphkit::face::attributes::attribute_direction(
                &model.inner,
                &meshes,
                &labels,
                attribute,
            )
        })
        .map_err(input)?;
    let d = PyDict::new(py);
    let vec = |v: &Vec<f64>| array_out(py, v.clone(), &[v.len()]);
    d.set_item("attribute", &a.attribute)?;
    d.set_item("shape", vec(&a.shape)?)?;
    d.set_item("color", vec(&a.color)?)?;
    d.set_item("shape_coefficients", vec(&a.shape_coefficients)?)?;
    d.set_item("color_coefficients", vec(&a.color_coefficients)?)?;
    d.set_item("expression_coefficients", vec(&a.expression_coefficients)?)?;
    d.set_item("label_mean", a.label_mean)?;
    d.set_item("label_std", a.label_std)?;
    d.set_item("faces", a.faces)?;
    Ok(d)
}

/// An 8-bit image for the landmark networks and the fit (uint8 only: they see photos).
pub(crate) fn photo_in(obj: &Bound<'_, PyAny>) -> PyResult<morphkit::raster::AnyImage> {
    match image_in(obj, "image")?.image {
        AnyImg::U8(i) => Ok(morphkit::raster::AnyImage::U8(i)),
        AnyImg::U16(i) => Ok(morphkit::raster::AnyImage::U16(i)),
        AnyImg::F32(_) => Err(input("image: float32; expected uint8 or uint16")),
    }
}

/// The faces in a photo (uint8/uint16, [h, w] or [h, w, c]) found by MediaPipe's face
/// detector and 468-point face mesh (run by tract; the networks are built in, nothing is
/// downloaded), largest first: dicts with "points" [468, 2] (pixels), "z" [468], "score",
/// "presence" and "bbox" (x0, y0, x1, y1). An empty list when there is no face.
#[pyfunction]
pub(crate) fn landmarks<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyList>> {
    let img = photo_in(image)?;
    let faces = py
        .allow_threads(|| morphkit::landmarks::face_landmarks(&img))
        .map_err(input)?;
    let out = PyList::empty(py);
    for f in faces {
        let d = PyDict::new(py);
        d.set_item("points", points_out(py, &f.points)?)?;
        d.set_item("z", array_out(py, f.z.clone(), &[f.z.len()])?)?;
        d.set_item("score", f.score)?;
        d.set_item("presence", f.presence)?;
        d.set_item("bbox", f.bbox.to_vec())?;
        out.append(d)?;
    }
    Ok(out)
}

/// Fits the face model to a photo: landmarks [468, 2] (MediaPipe) or [68, 2] (ibug) in
/// pixels, found automatically (the largest face) when None; stage "landmarks" (camera and
/// shape from the landmarks, then the light) or "full" (then analysis by synthesis on the
/// photo, `iterations` steps, each reported to progress(1)). Returns a dict: "shape",
/// "color", "expression" coefficients (σ units); "vertices" (the fitted face [n, 3] in model
/// units); "landmark_rms_px", "photometric_rms"; "camera" (a dict: "rotation" [3, 3],
/// "translation" [3], "model" "orthographic" with "scale" px per model unit, or
/// "perspective" with "focal_px" and "principal"; "euler_deg" yaw, pitch, roll; "matrix"
/// the 3 × 4 projection to pixels); "illumination" (a dict: "ambient" RGB, "lights" a list
/// of {"direction", "intensity"}, "contrast", "gains", "offsets"); "landmark_vertices" (the
/// model vertex of each landmark at the end); "texture" [n, 3] float32 (colours read from
/// the photo, illumination divided out; model colours where hidden) and
/// "texture_from_photo" [n] (the weight of the photo in each); with texture_map_size,
/// "texture_map" [size, size, 3] float32 over the model's texture coordinates; "stages" (a
/// list of {"name", "iterations", "seconds", "losses"}). As `morphkit face fit`.
#[pyfunction]
#[pyo3(signature = (model, image, landmarks = None, stage = "full", iterations = None, prior = None, progress = None, texture_map_size = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit<'py>(
    py: Python<'py>,
    model: &FaceModel,
    image: &Bound<'py, PyAny>,
    landmarks: Option<&Bound<'py, PyAny>>,
    stage: &str,
    iterations: Option<usize>,
    prior: Option<f64>,
    progress: Option<Py<PyAny>>,
    texture_map_size: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::face::fit::{
        fit_face_with_progress, FitInput, FitOptions, ImageFitOptions, LandmarkMap, Photo,
    };
    let img = photo_in(image)?;
    let given = landmarks.map(|l| points2(l, "landmarks")).transpose()?;
    let mut options = FitOptions {
        texture_map: texture_map_size,
        ..FitOptions::default()
    };
    match stage {
        "full" => {
            let mut o = ImageFitOptions::default();
            if let Some(n) = iterations {
                o.iterations = n;
            }
            if let Some(p) = prior {
                o.prior = p;
                o.color_prior = p;
            }
            options.image = Some(o);
        }
        "landmarks" => {
            options.image = None;
            if let Some(n) = iterations {
                options.landmarks.rounds = n;
            }
        }
        other => {
            return Err(input(format!(
                "stage '{other}': expected full or landmarks"
            )))
        }
    }
    if let Some(p) = prior {
        options.landmarks.prior = p;
        options.light.prior = p;
    }
    let cb = Callback::new(progress);
    let m = &model.inner;
    let result = py.allow_threads(|| -> Result<_, String> {
        let points = match given {
            Some(p) => p,
            None => {
                morphkit::landmarks::shared()
                    .and_then(|l| l.largest_face(&img))
                    .map_err(|e| format!("landmarks of the image: {e}"))?
                    .points
            }
        };
        let map = LandmarkMap::for_count(points.len()).ok_or_else(|| {
            format!(
                "{} landmarks; expected 468 (mediapipe468) or 68 (ibug68)",
                points.len()
            )
        })?;
        let correspondences = map.resolve(m, points.len()).map_err(|e| e.to_string())?;
        let photo = Photo::from_image(&img);
        let input = FitInput {
            photo: &photo,
            points: &points,
            correspondences: &correspondences,
        };
        let fit = fit_face_with_progress(m, &[input], &options, &|n| cb.add(n))
            .map_err(|e| e.to_string())?;
        let mesh = m.instance(&fit.coefficients).map_err(|e| e.to_string())?;
        Ok((fit, mesh))
    });
    cb.finish()?;
    let (fit, mesh) = result.map_err(input)?;
    let d = PyDict::new(py);
    coefficients_out(py, &fit.coefficients, &d)?;
    let v = &fit.views[0];
    d.set_item("landmark_rms_px", v.landmark_error.rms_px)?;
    d.set_item("photometric_rms", v.photometric_rms)?;
    d.set_item("vertices", rows_out(py, &mesh.positions)?)?;
    d.set_item("camera", camera_out(py, &v.camera)?)?;
    d.set_item("illumination", illumination_out(py, &v.illumination)?)?;
    d.set_item(
        "landmark_vertices",
        array_out(
            py,
            v.landmark_vertices.clone(),
            &[v.landmark_vertices.len()],
        )?,
    )?;
    let colors = &fit.texture.colors;
    d.set_item(
        "texture",
        array_out(
            py,
            colors.iter().flatten().copied().collect(),
            &[colors.len(), 3],
        )?,
    )?;
    let from = &fit.texture.from_photo;
    d.set_item(
        "texture_from_photo",
        array_out(py, from.clone(), &[from.len()])?,
    )?;
    if let Some(map) = &fit.texture_map {
        d.set_item(
            "texture_map",
            array_out(
                py,
                map.rgb.iter().flatten().copied().collect(),
                &[map.size, map.size, 3],
            )?,
        )?;
    }
    let stages = PyList::empty(py);
    for st in &fit.stages {
        let sd = PyDict::new(py);
        sd.set_item("name", st.name)?;
        sd.set_item("iterations", st.iterations)?;
        sd.set_item("seconds", st.seconds)?;
        sd.set_item("losses", st.losses.clone())?;
        stages.append(sd)?;
    }
    d.set_item("stages", stages)?;
    Ok(d)
}

/// A fitted camera as a dict (see `fit`).
pub(crate) fn camera_out<'py>(
    py: Python<'py>,
    c: &morphkit::face::fit::FitCamera,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::face::fit::CameraModel;
    let d = PyDict::new(py);
    d.set_item("rotation", rows_out(py, &c.rotation)?)?;
    d.set_item("translation", c.translation.to_vec())?;
    match c.model {
        CameraModel::Orthographic { scale } => {
            d.set_item("model", "orthographic")?;
            d.set_item("scale", scale)?;
        }
        CameraModel::Perspective {
            focal_px,
            principal,
        } => {
            d.set_item("model", "perspective")?;
            d.set_item("focal_px", focal_px)?;
            d.set_item("principal", principal.to_vec())?;
        }
    }
    d.set_item("euler_deg", c.euler_deg().to_vec())?;
    d.set_item("matrix", rows_out(py, &c.matrix())?)?;
    Ok(d)
}

/// Light and colour parameters as a dict (see `fit`).
pub(crate) fn illumination_out<'py>(
    py: Python<'py>,
    l: &morphkit::render::Illumination,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("ambient", l.ambient.to_vec())?;
    let lights = PyList::empty(py);
    for light in &l.lights {
        let ld = PyDict::new(py);
        ld.set_item("direction", light.direction.to_vec())?;
        ld.set_item("intensity", light.intensity.to_vec())?;
        lights.append(ld)?;
    }
    d.set_item("lights", lights)?;
    d.set_item("contrast", l.contrast)?;
    d.set_item("gains", l.gains.to_vec())?;
    d.set_item("offsets", l.offsets.to_vec())?;
    Ok(d)
}

/// synth_faces(count=200, seed=1, subdivisions=3) -> dict: a synthetic population of
/// registered faces (MediaPipe's canonical face, subdivided, deformed by smooth random bumps
/// and painted; vertices 0–467 are its landmarks; cm): "faces" a list of [n, 3] vertex
/// arrays, "colors" a list of [n, 3] in [0, 1], "triangles" [t, 3] (shared), "labels"
/// [count, 3] and "attributes" (the label names: weight, masculinity, smile). The same faces
/// as `morphkit face synth`, ready for FaceModel.build and attribute_direction.
#[pyfunction]
#[pyo3(signature = (count = 200, seed = 1, subdivisions = 3))]
pub(crate) fn synth_faces<'py>(
    py: Python<'py>,
    count: usize,
    seed: u64,
    subdivisions: u32,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::face::synth::{Generator, ATTRIBUTES};
    if subdivisions > 5 {
        return Err(input(format!(
            "subdivisions {subdivisions}: expected 0 to 5"
        )));
    }
    let faces = py.allow_threads(|| Generator::new(subdivisions).population(seed, count));
    let d = PyDict::new(py);
    let vertices = PyList::empty(py);
    let colors = PyList::empty(py);
    for f in &faces {
        vertices.append(rows_out(py, &f.mesh.positions)?)?;
        let c: Vec<[f64; 3]> = f.mesh.colors.iter().map(|c| c.map(f64::from)).collect();
        colors.append(rows_out(py, &c)?)?;
    }
    let triangles: Vec<[u32; 3]> = faces
        .first()
        .map(|f| f.mesh.triangles().collect())
        .unwrap_or_default();
    d.set_item("faces", vertices)?;
    d.set_item("colors", colors)?;
    d.set_item("triangles", triangles_out(py, &triangles)?)?;
    let labels: Vec<[f64; 3]> = faces.iter().map(|f| f.labels).collect();
    d.set_item("labels", rows_out(py, &labels)?)?;
    d.set_item("attributes", ATTRIBUTES.to_vec())?;
    Ok(d)
}
