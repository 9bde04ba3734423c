//! The keyword options of `curvest.estimate`: the options of `curvest estimate` with Python
//! names (`--support-factor` is `support_factor`, `--normals` is `normal_weighting` since
//! `normals` is the array of given normals), parsed by the library's own parsers into the
//! registry's [`MethodOptions`], with the CLI's defaults.

use curvest::cloud::{CloudNormalOptions, NormalMethod, DEFAULT_NORMAL_K};
use curvest::curvature::registry::MethodOptions;
use curvest::curvature::SupportKind;
use curvest::fit::{FitModel, SamplerKind, WeightKind};
use curvest::geometry::{NormalWeighting, Point3};
use curvest::neighborhood::SupportOptions;
use curvest::robust::{Acceleration, FixedScale, LossKind, Mad, ScaleKind};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::to_py;

/// Every option by its Python name, in the order of `curvest estimate --help`.
pub const NAMES: &[&str] = &[
    "sampler",
    "loss",
    "loss_param",
    "scale",
    "sigma",
    "support_factor",
    "support",
    "fit_model",
    "weight",
    "thesis_normals",
    "knn",
    "max_iter",
    "tol",
    "irls_acceleration",
    "threads",
    "normal_weighting",
    "as_cloud",
    "recompute_normals",
    "viewpoint",
    "normal_k",
    "cloud_normals",
    "derivatives",
    "keep_orientation",
];

/// The options as given, with the CLI's defaults for the missing ones.
#[derive(Debug)]
pub struct EstimateOptions {
    sampler: String,
    loss: String,
    loss_param: Option<f64>,
    scale: String,
    sigma: Option<f64>,
    support_factor: f64,
    support: String,
    fit_model: String,
    weight: String,
    thesis_normals: bool,
    knn: usize,
    max_iter: usize,
    tol: f64,
    irls_acceleration: String,
    threads: Option<usize>,
    normal_weighting: String,
    as_cloud: bool,
    recompute_normals: bool,
    viewpoint: Option<[f64; 3]>,
    normal_k: Option<usize>,
    cloud_normals: Option<String>,
    derivatives: bool,
    keep_orientation: bool,
}

impl Default for EstimateOptions {
    /// The defaults of `curvest estimate`.
    fn default() -> Self {
        Self {
            sampler: "dense".into(),
            loss: "geman-mcclure".into(),
            loss_param: None,
            scale: "mad".into(),
            sigma: None,
            support_factor: SupportOptions::DEFAULT_FACTOR,
            support: SupportKind::default().name().into(),
            fit_model: "plain".into(),
            weight: "softened-inverse-squared-distance".into(),
            thesis_normals: false,
            knn: SupportOptions::DEFAULT_KNN,
            max_iter: 50,
            tol: 1e-10,
            irls_acceleration: "anderson".into(),
            threads: None,
            normal_weighting: "hybrid".into(),
            as_cloud: false,
            recompute_normals: false,
            viewpoint: None,
            normal_k: None,
            cloud_normals: None,
            derivatives: false,
            keep_orientation: false,
        }
    }
}

/// What a run needs beyond the method: threads, normals, paths.
#[derive(Debug)]
pub struct Run {
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Vertex-normal weighting on meshes.
    pub weighting: NormalWeighting,
    /// Normal options of the cloud path.
    pub cloud_normals: CloudNormalOptions,
    /// Whether a mesh is taken as a cloud.
    pub as_cloud: bool,
    /// Whether derivatives are asked for.
    pub derivatives: bool,
    /// Whether a mesh keeps its winding (no coherent orientation).
    pub keep_orientation: bool,
    /// The cloud-only options that were given (an error on a mesh, as in the CLI).
    pub cloud_only: Vec<&'static str>,
}

fn positive(name: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: {x} must be a positive finite number"
        )))
    }
}

fn at_least(name: &str, x: i64, least: i64) -> PyResult<usize> {
    if x >= least {
        Ok(x as usize)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: {x} must be at least {least}"
        )))
    }
}

impl EstimateOptions {
    /// Reads the keyword options; an unknown name is a `TypeError` that lists the known ones,
    /// a value of the wrong type a `TypeError`, a value out of range a `ValueError`.
    pub fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut o = Self::default();
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            if v.is_none() {
                continue; // None: the default
            }
            let s = || -> PyResult<String> {
                v.extract::<String>()
                    .map_err(|_| PyTypeError::new_err(format!("{key} must be a str")))
            };
            let f = || -> PyResult<f64> {
                v.extract::<f64>()
                    .map_err(|_| PyTypeError::new_err(format!("{key} must be a number")))
            };
            let i = || -> PyResult<i64> {
                if v.is_instance_of::<pyo3::types::PyBool>() {
                    return Err(PyTypeError::new_err(format!("{key} must be an int")));
                }
                v.extract::<i64>()
                    .map_err(|_| PyTypeError::new_err(format!("{key} must be an int")))
            };
            let b = || -> PyResult<bool> {
                v.extract::<bool>()
                    .map_err(|_| PyTypeError::new_err(format!("{key} must be a bool")))
            };
            match key.as_str() {
                "sampler" => o.sampler = s()?,
                "loss" => o.loss = s()?,
                "loss_param" => o.loss_param = Some(positive(&key, f()?)?),
                "scale" => o.scale = s()?,
                "sigma" => o.sigma = Some(positive(&key, f()?)?),
                "support_factor" => o.support_factor = positive(&key, f()?)?,
                "support" => o.support = s()?,
                "fit_model" => o.fit_model = s()?,
                "weight" => o.weight = s()?,
                "thesis_normals" => o.thesis_normals = b()?,
                "knn" => o.knn = at_least(&key, i()?, 1)?,
                "max_iter" => o.max_iter = at_least(&key, i()?, 1)?,
                "tol" => o.tol = positive(&key, f()?)?,
                "irls_acceleration" => o.irls_acceleration = s()?,
                "threads" => o.threads = Some(at_least(&key, i()?, 1)?),
                "normal_weighting" => o.normal_weighting = s()?,
                "as_cloud" => o.as_cloud = b()?,
                "recompute_normals" => o.recompute_normals = b()?,
                "viewpoint" => {
                    let p: Vec<f64> = v.extract().map_err(|_| {
                        PyTypeError::new_err("viewpoint must be three numbers x, y, z")
                    })?;
                    if p.len() != 3 || p.iter().any(|x| !x.is_finite()) {
                        return Err(PyValueError::new_err(format!(
                            "viewpoint: {p:?} is not three finite numbers x, y, z"
                        )));
                    }
                    o.viewpoint = Some([p[0], p[1], p[2]]);
                }
                "normal_k" => o.normal_k = Some(at_least(&key, i()?, 3)?),
                "cloud_normals" => o.cloud_normals = Some(s()?),
                "derivatives" => o.derivatives = b()?,
                "keep_orientation" => o.keep_orientation = b()?,
                _ => {
                    return Err(PyTypeError::new_err(format!(
                        "unknown option `{key}` (known: {})",
                        NAMES.join(", ")
                    )))
                }
            }
        }
        Ok(o)
    }

    /// The registry's options and the run's, through the library's parsers (the same calls as
    /// `make_estimator` in src/main.rs).
    pub fn build(&self) -> PyResult<(MethodOptions, Run)> {
        if self.scale == "fixed" && self.sigma.is_none() {
            return Err(PyValueError::new_err("scale='fixed' needs sigma=VALUE"));
        }
        let scale = match self.scale.as_str() {
            "mad" => ScaleKind::Mad(Mad::DEFAULT),
            "fixed" => ScaleKind::Fixed(FixedScale::new(self.sigma.unwrap_or(0.0)).map_err(to_py)?),
            other => {
                return Err(PyValueError::new_err(format!(
                    "invalid parameter `scale`: unknown scale `{other}` (known: mad, fixed)"
                )))
            }
        };
        let method = MethodOptions {
            sampler: SamplerKind::from_name(&self.sampler).map_err(to_py)?,
            loss: LossKind::from_name(&self.loss, self.loss_param).map_err(to_py)?,
            scale,
            support: SupportOptions::default()
                .with_factor(self.support_factor)
                .and_then(|s| s.with_knn(self.knn))
                .map(|s| s.with_robust_normals(!self.thesis_normals))
                .map_err(to_py)?,
            support_kind: SupportKind::from_name(&self.support).map_err(to_py)?,
            fit_model: FitModel::from_name(&self.fit_model).map_err(to_py)?,
            weight: WeightKind::from_name(&self.weight).map_err(to_py)?,
            max_iter: self.max_iter,
            tol: self.tol,
            acceleration: Acceleration::from_name(&self.irls_acceleration).map_err(to_py)?,
            derivatives: self.derivatives,
            radius: None,
            surface_stats: None,
        };
        let weighting = NormalWeighting::ALL
            .into_iter()
            .find(|w| w.name() == self.normal_weighting)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "invalid parameter `normal_weighting`: unknown weighting `{}` (known: {})",
                    self.normal_weighting,
                    NormalWeighting::ALL.map(NormalWeighting::name).join(", ")
                ))
            })?;
        let cloud_normals = CloudNormalOptions::default()
            .with_k(self.normal_k.unwrap_or(DEFAULT_NORMAL_K))
            .and_then(|o| o.with_viewpoint(self.viewpoint.map(|p| Point3::new(p[0], p[1], p[2]))))
            .map(|o| o.with_recompute(self.recompute_normals))
            .and_then(|o| match &self.cloud_normals {
                Some(name) => NormalMethod::from_name(name).map(|m| o.with_method(m)),
                None => Ok(o),
            })
            .map_err(to_py)?;
        let mut cloud_only = Vec::new();
        if self.recompute_normals {
            cloud_only.push("recompute_normals");
        }
        if self.viewpoint.is_some() {
            cloud_only.push("viewpoint");
        }
        if self.normal_k.is_some() {
            cloud_only.push("normal_k");
        }
        if self.cloud_normals.is_some() {
            cloud_only.push("cloud_normals");
        }
        let run = Run {
            threads: self.threads,
            weighting,
            cloud_normals,
            as_cloud: self.as_cloud,
            derivatives: self.derivatives,
            keep_orientation: self.keep_orientation,
            cloud_only,
        };
        Ok((method, run))
    }
}
