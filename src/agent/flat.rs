//! A network's trainable variables as views of one flat buffer, and Adam on it: whatever
//! touches every parameter at once — the gradient, its elementwise clamp, the Adam update, the
//! copy to a target network — is a few whole-buffer tensor ops, not a loop over parameters.

use tch::nn::VarStore;
use tch::{Kind, Tensor};

/// The trainable variables of a var store, moved into one contiguous buffer: each variable
/// keeps its name, shape and value (so checkpoints save and load as before) but its storage is
/// a slice of [`FlatParams::values`].
pub struct FlatParams {
    /// The variables, in the var store's order.
    params: Vec<Tensor>,
    flat: Tensor,
}

impl FlatParams {
    /// Moves `vs`'s trainable variables (all of one float kind) into one buffer, values kept.
    pub fn new(vs: &VarStore) -> FlatParams {
        let mut params = vs.trainable_variables();
        let total: i64 = params.iter().map(|p| p.numel() as i64).sum();
        let flat = Tensor::zeros([total], (Kind::Float, vs.device()));
        tch::no_grad(|| {
            let mut offset = 0;
            for p in &mut params {
                let n = p.numel() as i64;
                let mut slot = flat.narrow(0, offset, n).view(p.size().as_slice());
                slot.copy_(p);
                p.set_data(&slot);
                offset += n;
            }
        });
        FlatParams { params, flat }
    }

    /// Every parameter's value, flat.
    pub fn values(&self) -> &Tensor {
        &self.flat
    }

    /// The gradient of `loss` with respect to every parameter, flat (one buffer, laid out as
    /// [`FlatParams::values`]); the parameters' own `.grad` stay untouched.
    pub fn gradient(&self, loss: &Tensor) -> Tensor {
        let grads = Tensor::run_backward(&[loss], &self.params, false, false);
        Tensor::internal_chunk_cat(&grads, 0, 1).view([-1])
    }
}

/// Adam (β₁ 0.9, β₂ 0.999, ε 1e-8, no weight decay: libtorch's defaults) on a flat buffer of
/// parameters: m ← β₁m + (1−β₁)g, v ← β₂v + (1−β₂)g², p ← p − lr/(1−β₁ᵗ) · m / (√v/√(1−β₂ᵗ) + ε).
pub struct Adam {
    learning_rate: f64,
    m: Tensor,
    v: Tensor,
    steps: i32,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-8;

impl Adam {
    /// Fresh moments for parameters shaped like `params`.
    pub fn new(params: &Tensor, learning_rate: f64) -> Adam {
        Adam { learning_rate, m: params.zeros_like(), v: params.zeros_like(), steps: 0 }
    }

    /// One update of `params` in place with `grad` (both flat, of the same layout).
    pub fn step(&mut self, params: &Tensor, grad: &Tensor) {
        self.steps += 1;
        let correction1 = 1.0 - BETA1.powi(self.steps);
        let correction2 = 1.0 - BETA2.powi(self.steps);
        tch::no_grad(|| {
            let _ = self.m.lerp_(grad, 1.0 - BETA1);
            let _ = self.v.lerp_(&grad.square(), 1.0 - BETA2);
            let mut denom = self.v.sqrt();
            let _ = denom.g_div_scalar_(correction2.sqrt()).g_add_scalar_(EPS);
            let _ = params
                .shallow_clone()
                .addcdiv_(&(&self.m * (-self.learning_rate / correction1)), &denom);
        });
    }
}
