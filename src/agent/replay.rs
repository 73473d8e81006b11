//! The replay buffer of the DQN learners, in tensors allocated once: a ring of transitions
//! (observation, action, reward, next observation, terminated) sampled uniformly.

use rand::RngExt;
use tch::{Device, Kind, Tensor};

pub struct Replay {
    obs: Tensor,
    next_obs: Tensor,
    actions: Tensor,
    rewards: Tensor,
    terminated: Tensor,
    capacity: i64,
    len: i64,
    next: i64,
}

/// A sampled batch.
pub struct Batch {
    pub obs: Tensor,
    pub actions: Tensor,
    pub rewards: Tensor,
    pub next_obs: Tensor,
    /// 1 where the episode ended by itself (no bootstrap), 0 otherwise (truncation included).
    pub terminated: Tensor,
}

impl Replay {
    /// Room for `capacity` transitions of observations shaped `shape`.
    pub fn new(capacity: i64, shape: &[i64]) -> Replay {
        let mut full = vec![capacity];
        full.extend_from_slice(shape);
        let f = (Kind::Float, Device::Cpu);
        Replay {
            obs: Tensor::zeros(full.as_slice(), f),
            next_obs: Tensor::zeros(full.as_slice(), f),
            actions: Tensor::zeros([capacity], (Kind::Int64, Device::Cpu)),
            rewards: Tensor::zeros([capacity], f),
            terminated: Tensor::zeros([capacity], f),
            capacity,
            len: 0,
            next: 0,
        }
    }

    pub fn len(&self) -> i64 {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one transition, overwriting the oldest when full. `obs` and `next_obs` are
    /// tensors of the buffer's observation shape.
    pub fn push(
        &mut self,
        obs: &Tensor,
        action: i64,
        reward: f64,
        next_obs: &Tensor,
        terminated: bool,
    ) {
        let i = self.next;
        self.obs.get(i).copy_(obs);
        self.next_obs.get(i).copy_(next_obs);
        let _ = self.actions.get(i).fill_(action);
        let _ = self.rewards.get(i).fill_(reward);
        let _ = self.terminated.get(i).fill_(f64::from(u8::from(terminated)));
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// `size` transitions drawn uniformly (with replacement) with `rng`.
    pub fn sample(&self, size: i64, rng: &mut impl rand::Rng) -> Batch {
        let picks: Vec<i64> = (0..size).map(|_| rng.random_range(0..self.len)).collect();
        let index = Tensor::from_slice(&picks);
        Batch {
            obs: self.obs.index_select(0, &index),
            actions: self.actions.index_select(0, &index),
            rewards: self.rewards.index_select(0, &index),
            next_obs: self.next_obs.index_select(0, &index),
            terminated: self.terminated.index_select(0, &index),
        }
    }
}
