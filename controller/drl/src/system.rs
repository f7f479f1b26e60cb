//! The learning systems: M decentralized learners (Algorithm 1) or one centralized learner.
//!
//! Both keep, per learner, the pending `(s, a)` of the previous step (active features and
//! action index). [`System::select`] picks the new actions and [`System::learn`] applies the
//! SARSA(lambda) update of the pending pair with `Q(s', a')` of that selection.

use rand_chacha::ChaCha8Rng;
use shortest::Shortest;

use crate::actions::{ActionSet, JointActions};
use crate::config::{
    ControllerConfig, CrlReward, DrawSharing, ExplorationParams, ExplorationRule, Scheme,
};
use crate::features::{ActiveSet, FeatureMap, Features};
use crate::policy_file::UnitState;
use crate::sarsa::Learner;
use crate::trace::Traces;
use crate::transfer::{self, Draws, Selection};

/// One learner with its view of the observation and its step buffers.
#[derive(Clone, Debug)]
pub(crate) struct Unit {
    pub learner: Learner,
    features: Features,
    state: Vec<usize>,
    /// Earlier unit with the same state and features, whose active set is reused.
    share: Option<usize>,
    x: Vec<f64>,
    pub active: ActiveSet,
    pub prev: ActiveSet,
    q: Vec<f64>,
    /// Action of the pending `(s, a)`, and `Q(s', a')` of the latest selection.
    pub action: usize,
    pub prev_action: usize,
    q_next: f64,
}

impl Unit {
    fn new(learner: Learner, features: Features, state: Vec<usize>, share: Option<usize>) -> Self {
        let n = learner.n_actions();
        Self {
            learner,
            features,
            x: vec![0.0; state.len()],
            state,
            share,
            active: ActiveSet::default(),
            prev: ActiveSet::default(),
            q: vec![0.0; n],
            action: 0,
            prev_action: 0,
            q_next: 0.0,
        }
    }
}

/// Per-step inputs of a selection.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepCtx {
    pub scheme: Scheme,
    pub epsilon: f64,
    pub tau: f64,
    pub beta: f64,
    pub exploration: ExplorationParams,
    /// False: greedy only (no exploration, no transfer).
    pub explore: bool,
}

/// DRL (one unit per agent) or CRL (one unit over the joint actions).
#[derive(Clone, Debug)]
pub(crate) struct System {
    pub units: Vec<Unit>,
    sets: Vec<ActionSet>,
    rho: Vec<f64>,
    joint: Option<JointActions>,
    crl_reward: CrlReward,
    split: Vec<usize>,
}

impl System {
    /// Builds the learners of a validated configuration.
    pub fn new(c: &ControllerConfig) -> Self {
        let sets: Vec<ActionSet> = c.agents.iter().map(|a| a.actions).collect();
        let rho = c.agents.iter().map(|a| a.rho).collect();
        let mut units: Vec<Unit> = Vec::new();
        let (joint, crl_reward) = match (&c.crl, c.scheme) {
            (Some(crl), Scheme::Crl) => {
                let joint = JointActions::new(&sets).expect("validated joint set");
                let f = crl.features.build();
                let l = Learner::new(crl.sarsa, f.n_features(), joint.len());
                units.push(Unit::new(l, f, crl.state.clone(), None));
                (Some(joint), crl.reward)
            }
            _ => {
                for a in &c.agents {
                    let f = a.features.build();
                    let share = c
                        .agents
                        .iter()
                        .take(units.len())
                        .position(|b| b.state == a.state && b.features == a.features);
                    let l = Learner::new(a.sarsa, f.n_features(), a.actions.count);
                    units.push(Unit::new(l, f, a.state.clone(), share));
                }
                (None, CrlReward::Mean)
            }
        };
        let split = vec![0; sets.len()];
        Self {
            units,
            sets,
            rho,
            joint,
            crl_reward,
            split,
        }
    }

    fn features(&mut self, obs: &[f64]) {
        for m in 0..self.units.len() {
            if let Some(k) = self.units[m].share {
                let (head, tail) = self.units.split_at_mut(m);
                let src = &head[k].active;
                tail[0].active.set(&src.idx, &src.phi, src.norm);
            } else {
                let u = &mut self.units[m];
                for (x, &i) in u.x.iter_mut().zip(&u.state) {
                    *x = obs[i];
                }
                u.features.active(&u.x, &mut u.active);
            }
        }
    }

    /// Selects the actions for `obs` and writes their values into `out` (one per agent).
    /// `source` holds the source's action per agent when the scheme needs it.
    pub fn select(
        &mut self,
        obs: &[f64],
        source: &[f64],
        ctx: &StepCtx,
        rng: &mut ChaCha8Rng,
        out: &mut [f64],
    ) {
        self.features(obs);
        let e = &ctx.exploration;
        let (scheme, rule, epsilon) = if ctx.explore {
            (ctx.scheme, e.rule, ctx.epsilon)
        } else {
            (Scheme::Ind, ExplorationRule::EpsilonGreedy, 0.0)
        };
        let exploit = e.neash_exploit;
        let mut sel = Selection {
            scheme,
            rule,
            epsilon,
            tau: ctx.tau,
            beta: ctx.beta,
            random_ties: e.random_ties,
            neash_exploit: exploit,
            neash_spread: e.neash_spread,
            rho: 0.0,
            source: 0.0,
        };
        if let Some(joint) = &self.joint {
            let u = &mut self.units[0];
            let d = Draws::sample(Scheme::Crl, exploit, rng);
            let (learner, active) = (&u.learner, &u.active);
            let c = transfer::explore(&sel, d.u_e, joint.len(), rng, &mut u.q, |q| {
                learner.q_all(active, q)
            });
            u.finish(c);
            joint.split(c.action, &mut self.split);
            for ((o, s), &i) in out.iter_mut().zip(&self.sets).zip(&self.split) {
                *o = s.value(i);
            }
            return;
        }
        let mut shared = Draws::default();
        if ctx.explore {
            match e.draws {
                DrawSharing::Synchronized => shared = Draws::sample(scheme, exploit, rng),
                DrawSharing::Authors => shared.draw_transfer(scheme, exploit, rng),
                DrawSharing::Independent => {}
            }
        } else {
            shared.u_e = 1.0;
        }
        for (m, u) in self.units.iter_mut().enumerate() {
            let mut d = shared;
            if ctx.explore {
                match e.draws {
                    DrawSharing::Synchronized => {}
                    DrawSharing::Authors => d.draw_explore(scheme, exploit, rng),
                    DrawSharing::Independent => d = Draws::sample(scheme, exploit, rng),
                }
            }
            sel.rho = self.rho[m];
            sel.source = source.get(m).copied().unwrap_or(0.0);
            let (learner, active) = (&u.learner, &u.active);
            let c = transfer::select(&sel, &d, &self.sets[m], rng, &mut u.q, |q| {
                learner.q_all(active, q)
            });
            u.finish(c);
            out[m] = self.sets[m].value(c.action);
        }
    }

    /// Each agent's first action (index 0, no draw) for `obs`, into `out`: the authors'
    /// opening of an episode ([`crate::FirstAction::Fixed`]). Under CRL, joint index 0.
    pub fn select_first(&mut self, obs: &[f64], out: &mut [f64]) {
        self.features(obs);
        for u in &mut self.units {
            u.action = 0;
            u.q_next = u.learner.q(&u.active, 0);
        }
        for (o, s) in out.iter_mut().zip(&self.sets) {
            *o = s.value(0);
        }
    }

    /// A step without an update: every learner's step factor moves on.
    pub fn hold(&mut self) {
        self.units.iter_mut().for_each(|u| u.learner.hold());
    }

    /// SARSA(lambda) update of every learner's pending `(s, a)`: with `Q(s', a')` of the
    /// last [`select`](Self::select), or terminal when `terminal`.
    pub fn learn(&mut self, rewards: &[f64], terminal: bool) {
        if self.joint.is_some() {
            let r = match self.crl_reward {
                CrlReward::Mean => rewards.iter().sum::<f64>() / rewards.len() as f64,
                CrlReward::Agent(i) => rewards[i],
                CrlReward::Min => rewards.iter().copied().fold(f64::INFINITY, f64::min),
            };
            let u = &mut self.units[0];
            u.learner
                .update(&u.prev, u.prev_action, r, (!terminal).then_some(u.q_next));
            return;
        }
        for (m, &r) in rewards.iter().enumerate().take(self.units.len()) {
            // A unit sharing an earlier one's state shares the marks of its update too.
            let (head, tail) = self.units.split_at_mut(m);
            let marks = tail[0].share.map(|k| head[k].learner.traces().marks());
            let u = &mut tail[0];
            let next = (!terminal).then_some(u.q_next);
            u.learner
                .update_sharing(marks, &u.prev, u.prev_action, r, next);
        }
    }

    /// Makes the latest selection the pending `(s, a)`.
    pub fn commit(&mut self) {
        for u in &mut self.units {
            std::mem::swap(&mut u.active, &mut u.prev);
            u.prev_action = u.action;
        }
    }

    /// Drops every trace.
    pub fn clear_traces(&mut self) {
        self.units.iter_mut().for_each(|u| u.learner.clear_traces());
    }

    /// A new episode for every learner (traces and step factor).
    pub fn begin_episode(&mut self) {
        self.units
            .iter_mut()
            .for_each(|u| u.learner.begin_episode());
    }
}

impl Unit {
    /// Records a selection: its action and `Q(s', a')` for the next update.
    fn finish(&mut self, c: transfer::Choice) {
        self.q_next = if c.evaluated {
            self.q[c.action]
        } else {
            self.learner.q(&self.active, c.action)
        };
        self.action = c.action;
    }

    /// Bytes of the step buffers (active sets, Q scratch).
    pub fn buffer_bytes(&self) -> usize {
        let set = |s: &ActiveSet| s.idx.capacity() * 4 + s.phi.capacity() * 8;
        set(&self.active) + set(&self.prev) + self.q.capacity() * 8 + self.x.capacity() * 8
    }

    /// The pending pair and traces, for a snapshot.
    pub fn run_state(&self) -> UnitState {
        UnitState {
            prev_action: self.prev_action as u32,
            prev_idx: self.prev.idx.clone(),
            prev_phi: self.prev.phi.clone(),
            prev_norm: self.prev.norm,
            step_factor: self.learner.step_factor(),
            traces: self.learner.traces().triples().collect(),
        }
    }

    /// Restores [`run_state`](Self::run_state); `Err` if it does not fit this learner.
    pub fn set_run_state(&mut self, s: &UnitState) -> Result<(), String> {
        let (nf, na) = (self.learner.n_features(), self.learner.n_actions());
        if s.prev_action as usize >= na
            || s.prev_idx.len() != s.prev_phi.len()
            || s.prev_idx.iter().any(|&j| j as usize >= nf)
            || s.prev_phi.iter().any(|p| !p.is_finite())
            || !(s.prev_norm.is_finite() && s.prev_norm > 0.0)
        {
            return Err("pending state does not fit the learner".into());
        }
        let t = Traces::from_triples(nf, na, &s.traces).ok_or("traces do not fit the learner")?;
        if !self.learner.set_step_factor(s.step_factor) {
            return Err(format!(
                "step factor {} is not in (0, 1]",
                Shortest(s.step_factor)
            ));
        }
        self.learner.set_traces(t);
        self.prev_action = s.prev_action as usize;
        self.prev.set(&s.prev_idx, &s.prev_phi, s.prev_norm);
        Ok(())
    }
}

impl System {
    /// `Err` unless every unit that shares an earlier one's state also holds its pending
    /// state (a restored snapshot: the shared update takes that unit's marks). The values
    /// are finite ([`Unit::set_run_state`] checks them), so `==` is equality of the marks.
    pub fn check_shared_pending(&self) -> Result<(), String> {
        for (m, u) in self.units.iter().enumerate() {
            if let Some(k) = u.share {
                if u.prev != self.units[k].prev {
                    return Err(format!(
                        "the pending state of agent {m} differs from agent {k}'s, whose state it shares"
                    ));
                }
            }
        }
        Ok(())
    }

    /// Q of every action of unit `unit` at `obs` (no state changed).
    pub fn q_values(&self, unit: usize, obs: &[f64]) -> Option<Vec<f64>> {
        let u = self.units.get(unit)?;
        let x: Vec<f64> = u.state.iter().map(|&i| obs[i]).collect();
        let mut active = ActiveSet::default();
        u.features.active(&x, &mut active);
        let mut q = vec![0.0; u.learner.n_actions()];
        u.learner.q_all(&active, &mut q);
        Some(q)
    }
}
