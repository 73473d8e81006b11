//! Policies trained elsewhere: a network exported from PyTorch or stable-baselines3 as ONNX
//! (run by tract, pure Rust) or TorchScript (run by libtorch through tch), taking the
//! scenario's observation — `(batch, rows, features)` float32, or its flattened
//! `(batch, rows · features)` form — to `(batch, actions)` Q-values or logits.
//!
//! A file is checked against the scenario when it is loaded: its declared input and output
//! shapes (ONNX), or one forward of an empty observation (TorchScript); a mismatch is refused
//! with both shapes named.

use std::path::{Path, PathBuf};

use tract_onnx::prelude::{
    Datum, Framework, InferenceFact, InferenceModelExt, IntoRunnable, TValue, Tensor as OnnxTensor,
    TypedRunnableModel, tvec,
};
use tract_onnx::tract_hir::infer::Factoid;

#[derive(Debug, thiserror::Error)]
pub enum ExternalError {
    #[error(
        "{}: neither an ONNX model (.onnx) nor TorchScript (.pt, .pth, .ts); export the policy \
         with torch.onnx.export or torch.jit.trace/script",
        .0.display()
    )]
    UnknownFormat(PathBuf),
    #[error("{}: cannot load it as {format}: {message}", path.display())]
    Load { path: PathBuf, format: &'static str, message: String },
    #[error(
        "{}: its input is {found}, but the scenario's observation is {expected} \
         (batch, rows, features) or {flat} flattened",
        path.display()
    )]
    Input { path: PathBuf, found: String, expected: String, flat: String },
    #[error(
        "{}: its output is {found}, but the scenario has {actions} actions: (batch, {actions}) \
         was expected",
        path.display()
    )]
    Output { path: PathBuf, found: String, actions: usize },
    #[error("{}: running it failed: {message}", path.display())]
    Run { path: PathBuf, message: String },
}

/// How the model takes the observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum InputForm {
    /// `(batch, rows, features)`.
    Rows,
    /// `(batch, rows · features)`.
    Flat,
}

enum Runtime {
    Onnx(std::sync::Arc<TypedRunnableModel>),
    TorchScript(tch::CModule),
}

/// A loaded policy network, checked against the scenario's observation and actions.
pub struct ExternalModel {
    path: PathBuf,
    runtime: Runtime,
    form: InputForm,
    rows: usize,
    features: usize,
    actions: usize,
}

fn shape_text(dims: &[String]) -> String {
    format!("({})", dims.join(", "))
}

/// The refusal of an output shaped `dims` (its first axis shown as the batch).
fn output_refused(
    path: &Path,
    dims: impl Iterator<Item = String>,
    actions: usize,
) -> ExternalError {
    let mut found: Vec<String> = dims.collect();
    if let Some(first) = found.first_mut() {
        *first = "batch".into();
    }
    ExternalError::Output { path: path.to_owned(), found: shape_text(&found), actions }
}

impl ExternalModel {
    /// Loads `path` (by its extension) for observations of `rows × features` and `actions`
    /// actions.
    pub fn load(
        path: &Path,
        rows: usize,
        features: usize,
        actions: usize,
    ) -> Result<ExternalModel, ExternalError> {
        let extension = path.extension().and_then(|e| e.to_str()).unwrap_or_default();
        let (runtime, form) = match extension.to_ascii_lowercase().as_str() {
            "onnx" => load_onnx(path, rows, features, actions)?,
            "pt" | "pth" | "ts" => load_torchscript(path, rows, features, actions)?,
            _ => return Err(ExternalError::UnknownFormat(path.to_owned())),
        };
        Ok(ExternalModel { path: path.to_owned(), runtime, form, rows, features, actions })
    }

    /// The file's format, as the tables name the policy.
    pub fn format_name(&self) -> &'static str {
        match self.runtime {
            Runtime::Onnx(_) => "onnx",
            Runtime::TorchScript(_) => "torchscript",
        }
    }

    /// The model's values of each action for one observation (`rows × features`, row-major).
    pub fn scores(&self, observation: &[f32]) -> Result<Vec<f32>, ExternalError> {
        let failed = |message: String| ExternalError::Run { path: self.path.clone(), message };
        let shape = self.input_shape();
        let scores: Vec<f32> = match &self.runtime {
            Runtime::Onnx(plan) => {
                let input = OnnxTensor::from_shape(&shape, observation)
                    .map_err(|e| failed(e.to_string()))?;
                let outputs =
                    plan.run(tvec![TValue::from(input)]).map_err(|e| failed(e.to_string()))?;
                let output = outputs.first().ok_or_else(|| failed("no output".into()))?;
                let view =
                    output.to_plain_array_view::<f32>().map_err(|e| failed(e.to_string()))?;
                view.iter().copied().collect()
            }
            Runtime::TorchScript(module) => {
                let shape: Vec<i64> = shape.iter().map(|&d| d as i64).collect();
                let input = tch::Tensor::from_slice(observation).view(shape.as_slice());
                let output = tch::no_grad(|| module.forward_ts(&[input]))
                    .map_err(|e| failed(e.to_string()))?;
                Vec::<f32>::try_from(output.to_kind(tch::Kind::Float).flatten(0, -1))
                    .map_err(|e| failed(e.to_string()))?
            }
        };
        if scores.len() != self.actions {
            return Err(failed(format!("{} values for {} actions", scores.len(), self.actions)));
        }
        Ok(scores)
    }

    fn input_shape(&self) -> Vec<usize> {
        match self.form {
            InputForm::Rows => vec![1, self.rows, self.features],
            InputForm::Flat => vec![1, self.rows * self.features],
        }
    }
}

/// The scenario's observation shapes, for messages: `(batch, V, F)` and `(batch, V·F)`.
fn expected_shapes(rows: usize, features: usize) -> (String, String) {
    (format!("(batch, {rows}, {features})"), format!("(batch, {})", rows * features))
}

fn load_onnx(
    path: &Path,
    rows: usize,
    features: usize,
    actions: usize,
) -> Result<(Runtime, InputForm), ExternalError> {
    let load =
        |message: String| ExternalError::Load { path: path.to_owned(), format: "ONNX", message };
    let model = tract_onnx::onnx().model_for_path(path).map_err(|e| load(format!("{e:#}")))?;
    let fact = model.input_fact(0).map_err(|e| load(format!("{e:#}")))?;
    // Each declared dimension: a number, or a name (a dynamic axis).
    let declared: Vec<Option<i64>> =
        fact.shape.dims().map(|d| d.concretize().and_then(|d| d.to_i64().ok())).collect();
    let text: Vec<String> =
        declared.iter().map(|d| d.map_or_else(|| "batch".to_owned(), |d| d.to_string())).collect();
    let (expected, flat) = expected_shapes(rows, features);
    let refused = || ExternalError::Input {
        path: path.to_owned(),
        found: shape_text(&text),
        expected: expected.clone(),
        flat: flat.clone(),
    };
    let fits = |dim: Option<i64>, size: usize| dim.is_none_or(|d| d == size as i64);
    let batch_fits = declared.first().is_some_and(|&b| fits(b, 1));
    let form = match declared.as_slice() {
        [_, r, f] if batch_fits && fits(*r, rows) && fits(*f, features) => InputForm::Rows,
        [_, n] if batch_fits && fits(*n, rows * features) => InputForm::Flat,
        _ => return Err(refused()),
    };
    let shape = match form {
        InputForm::Rows => vec![1, rows, features],
        InputForm::Flat => vec![1, rows * features],
    };
    let typed = model
        .with_input_fact(0, InferenceFact::dt_shape(f32::datum_type(), shape))
        .and_then(|m| m.into_optimized())
        .map_err(|e| load(format!("{e:#}")))?;
    let output = typed.output_fact(0).map_err(|e| load(format!("{e:#}")))?;
    if output.shape.as_concrete() != Some(&[1, actions][..]) {
        return Err(output_refused(path, output.shape.iter().map(|d| d.to_string()), actions));
    }
    let plan = typed.into_runnable().map_err(|e| load(format!("{e:#}")))?;
    Ok((Runtime::Onnx(plan), form))
}

fn load_torchscript(
    path: &Path,
    rows: usize,
    features: usize,
    actions: usize,
) -> Result<(Runtime, InputForm), ExternalError> {
    let module = tch::CModule::load(path).map_err(|e| ExternalError::Load {
        path: path.to_owned(),
        format: "TorchScript",
        message: first_line(&e.to_string()),
    })?;
    // TorchScript declares no shapes: one forward of an empty observation in each form says
    // which it takes.
    let (rows_i, features_i) = (rows as i64, features as i64);
    let attempts = [
        (InputForm::Rows, vec![1, rows_i, features_i]),
        (InputForm::Flat, vec![1, rows_i * features_i]),
    ];
    for (form, shape) in attempts {
        let zeros = tch::Tensor::zeros(shape.as_slice(), (tch::Kind::Float, tch::Device::Cpu));
        let Ok(output) = tch::no_grad(|| module.forward_ts(&[zeros])) else { continue };
        let size = output.size();
        if size != [1, actions as i64] {
            return Err(output_refused(path, size.iter().map(|d| d.to_string()), actions));
        }
        return Ok((Runtime::TorchScript(module), form));
    }
    let (expected, flat) = expected_shapes(rows, features);
    Err(ExternalError::Input {
        path: path.to_owned(),
        found: "a shape that neither form fits (its forward failed on both)".into(),
        expected,
        flat,
    })
}

/// The first line of a libtorch message (the rest is its C++ backtrace).
fn first_line(message: &str) -> String {
    message.lines().next().unwrap_or_default().to_owned()
}
