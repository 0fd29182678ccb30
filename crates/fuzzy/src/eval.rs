//! The precompiled evaluation plan and the hot path (fuzzification, rule firing, implication
//! and aggregation; defuzzification is in [`crate::defuzz`], validation in [`crate::validate`]).
//!
//! At load time every Mamdani output term (and its complement, for negated consequents) is
//! sampled once on the output grid, so inference is a handful of min/max passes over small
//! tables. With max aggregation, the implied sets of all rules that share a consequent collapse
//! exactly into one (`max_r min(w_r, µ) = min(max_r w_r, µ)`, and likewise for `prod`, since
//! rounding is monotone), and only the samples where some fired term is non-zero are visited.
//! Zero terms add exact zeros to the sums, so skipping them changes no bit of the result.

use crate::defuzz::defuzz;
use crate::{
    AggMethod, AndMethod, Connection, DefuzzMethod, FisParts, FisType, ImpMethod, OrMethod,
};

/// No slot (a 0 consequent).
const NONE: u32 = u32::MAX;
/// Antecedent flag: the term is negated.
const NEG: u32 = 1 << 31;

/// The degree an antecedent code refers to (complemented when negated).
#[inline(always)]
fn degree(code: u32, deg: &[f64]) -> f64 {
    let d = deg[(code & !NEG) as usize];
    if code & NEG != 0 { 1.0 - d } else { d }
}

/// AND over a rule's antecedents (don't-cares are absent: the identity, 1).
#[inline(always)]
fn and_fold(m: AndMethod, codes: &[u32], deg: &[f64]) -> f64 {
    let mut acc = 1.0f64;
    match m {
        AndMethod::Min => {
            for &c in codes {
                let d = degree(c, deg);
                if d < acc {
                    acc = d;
                }
                if acc == 0.0 {
                    break;
                }
            }
        }
        AndMethod::Prod => {
            for &c in codes {
                acc *= degree(c, deg);
                if acc == 0.0 {
                    break;
                }
            }
        }
    }
    acc
}

/// OR over a rule's antecedents (don't-cares are absent: the identity, 0).
#[inline(always)]
fn or_fold(m: OrMethod, codes: &[u32], deg: &[f64]) -> f64 {
    let mut acc = 0.0f64;
    for &c in codes {
        let d = degree(c, deg);
        acc = match m {
            OrMethod::Max => {
                if d > acc {
                    d
                } else {
                    acc
                }
            }
            OrMethod::Probor => acc + d - acc * d,
            OrMethod::Sum => acc + d,
        };
    }
    acc
}

/// One Mamdani output, precompiled.
#[derive(Debug, Clone)]
struct OutPlan {
    /// The sample points, Octave's `linspace(min, max, n)`.
    x: Vec<f64>,
    /// `2 · terms` rows of `x.len()` samples: term k at row `2k`, its complement at `2k + 1`.
    table: Vec<f64>,
    /// Per row, the inclusive index range outside which the row is 0 (`lo > hi` when all 0).
    span: Vec<(u32, u32)>,
    /// First slot of this output in the global strength vector.
    slot_off: usize,
    /// Number of slots (rows).
    n_slots: usize,
    /// Range midpoint: the result when nothing fired.
    mid: f64,
    /// The slots some rule uses as a consequent and whose set is not all zero, ascending.
    used: Vec<u32>,
}

/// One rule, precompiled: its antecedents `ant[start..end]`, weight and connection.
#[derive(Debug, Clone, Copy)]
struct CRule {
    start: u32,
    end: u32,
    weight: f64,
    or: bool,
    /// AND rules: bit d set for every plain antecedent degree d < 64. The rule cannot fire
    /// unless all of them are non-zero (min or product with 0 is 0).
    need: u64,
}

/// The precompiled evaluation plan of a [`crate::Fis`].
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    /// Per input-term degree, the input it reads.
    deg_input: Vec<u32>,
    /// Flattened antecedents: degree index, with [`NEG`] set for a negated term.
    ant: Vec<u32>,
    /// AND rules grouped by a key antecedent (a non-negated term): the rules keyed on degree `d`
    /// are `keyed[key_start[d]..key_start[d + 1]]`. When that degree is 0 the rule cannot fire
    /// (min or product with 0), so only the groups of non-zero degrees are visited.
    key_start: Vec<u32>,
    /// See `key_start`.
    keyed: Vec<u32>,
    /// Rules that have no key (OR rules, AND rules without a plain antecedent): always evaluated.
    unkeyed: Vec<u32>,
    /// Per rule: antecedent range, weight, connection (one load in the hot loop).
    crules: Vec<CRule>,
    /// Rule weights.
    weight: Vec<f64>,
    /// `cons[r * n_out + j]`: global slot (Mamdani) or term index (Sugeno) of rule r's consequent
    /// for output j, or [`NONE`].
    cons: Vec<u32>,
    n_out: usize,
    n_slots: usize,
    points: usize,
    outs: Vec<OutPlan>,
    max_agg_fast: bool,
}

/// Per-caller buffers for [`crate::Fis::eval_into`], made by [`crate::Fis::scratch`].
///
/// After an evaluation it also tells whether any rule fired ([`Scratch::max_firing`],
/// [`Scratch::fired`]). (Individual rule firing strengths are not exposed: with max aggregation
/// the evaluator keeps only the strength of each consequent.)
#[derive(Debug, Clone)]
pub struct Scratch {
    degrees: Vec<f64>,
    firing: Vec<f64>,
    strength: Vec<f64>,
    mu: Vec<f64>,
    active: Vec<u32>,
    max_firing: f64,
}

impl Scratch {
    /// The membership degree of every input term from the last evaluation, input by input in
    /// term order (NaN-free).
    #[must_use]
    pub fn degrees(&self) -> &[f64] {
        &self.degrees
    }

    /// The largest rule firing strength (`weight · AND/OR(µ…)`) of the last evaluation: 0 when
    /// no rule fired (every output is then the midpoint of its range), `NaN` when an input was
    /// `NaN` (nothing was evaluated) or before the first evaluation. Costs nothing extra to read.
    #[must_use]
    pub fn max_firing(&self) -> f64 {
        self.max_firing
    }

    /// Whether some rule fired (a strength above 0) in the last evaluation; `false` when none
    /// did, when an input was `NaN`, and before the first evaluation.
    #[must_use]
    pub fn fired(&self) -> bool {
        self.max_firing > 0.0
    }
}

/// Octave's (7.x) `linspace`: built symmetrically from both ends, exact ends and midpoint.
pub(crate) fn linspace(x1: f64, x2: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![x2];
    }
    if x1 == x2 {
        return vec![x2; n];
    }
    let mut v = vec![0.0; n];
    v[0] = x1;
    v[n - 1] = x2;
    let delta = (x2 - x1) / (n - 1) as f64;
    let n2 = n / 2;
    for i in 1..n2 {
        v[i] = x1 + i as f64 * delta;
        v[n - 1 - i] = x2 - i as f64 * delta;
    }
    if n % 2 == 1 {
        v[n2] = if x1 == -x2 { 0.0 } else { (x1 + x2) / 2.0 };
    }
    v
}

impl Plan {
    pub(crate) fn build(p: &FisParts, points: usize) -> Self {
        let n_out = p.outputs.len();
        let mut deg_input = Vec::new();
        let mut in_off = Vec::new();
        for (j, v) in p.inputs.iter().enumerate() {
            in_off.push(deg_input.len());
            deg_input.extend(std::iter::repeat_n(j as u32, v.terms.len()));
        }
        let mut ant = Vec::new();
        let mut ant_start = vec![0u32];
        for r in &p.rules {
            for (j, &t) in r.antecedents.iter().enumerate() {
                if t != 0 {
                    let i = (in_off[j] + t.unsigned_abs() as usize - 1) as u32;
                    ant.push(if t < 0 { i | NEG } else { i });
                }
            }
            ant_start.push(ant.len() as u32);
        }
        // Key each AND rule on its plain antecedent with the most sibling terms (most selective).
        let n_deg = deg_input.len();
        let mut groups: Vec<Vec<u32>> = vec![Vec::new(); n_deg];
        let mut unkeyed = Vec::new();
        for (r, rule) in p.rules.iter().enumerate() {
            let key = if rule.connection == Connection::And {
                rule.antecedents
                    .iter()
                    .enumerate()
                    .filter(|&(_, &t)| t > 0)
                    .max_by_key(|&(j, _)| p.inputs[j].terms.len())
                    .map(|(j, &t)| in_off[j] + t as usize - 1)
            } else {
                None
            };
            match key {
                Some(d) => groups[d].push(r as u32),
                None => unkeyed.push(r as u32),
            }
        }
        let mut key_start = vec![0u32];
        let mut keyed = Vec::new();
        for g in groups {
            keyed.extend(g);
            key_start.push(keyed.len() as u32);
        }
        let mamdani = p.kind == FisType::Mamdani;
        let mut outs = Vec::new();
        let mut slot_off = 0;
        if mamdani {
            for v in &p.outputs {
                let x = linspace(v.range[0], v.range[1], points);
                let n_slots = 2 * v.terms.len();
                let mut table = Vec::with_capacity(n_slots * points);
                let mut span = Vec::with_capacity(n_slots);
                for t in &v.terms {
                    for neg in [false, true] {
                        let row: Vec<f64> = x
                            .iter()
                            .map(|&xi| {
                                let m = t.mf.eval(xi);
                                let m = if m.is_nan() { 0.0 } else { m };
                                if neg { 1.0 - m } else { m }
                            })
                            .collect();
                        let lo = row.iter().position(|&m| m != 0.0);
                        let hi = row.iter().rposition(|&m| m != 0.0);
                        span.push(match (lo, hi) {
                            (Some(lo), Some(hi)) => (lo as u32, hi as u32),
                            _ => (1, 0),
                        });
                        table.extend(row);
                    }
                }
                let used = (0..n_slots as u32)
                    .filter(|&k| {
                        let (a, b) = span[k as usize];
                        a <= b
                            && p.rules.iter().any(|r| {
                                let c = r.consequents[outs.len()];
                                c != 0 && 2 * (c.unsigned_abs() - 1) + u32::from(c < 0) == k
                            })
                    })
                    .collect();
                outs.push(OutPlan {
                    used,
                    x,
                    table,
                    span,
                    slot_off,
                    n_slots,
                    mid: v.midpoint(),
                });
                slot_off += n_slots;
            }
        }
        let mut cons = Vec::with_capacity(p.rules.len() * n_out);
        for r in &p.rules {
            for (j, &c) in r.consequents.iter().enumerate() {
                cons.push(if c == 0 {
                    NONE
                } else if mamdani {
                    (outs[j].slot_off + 2 * (c.unsigned_abs() as usize - 1) + usize::from(c < 0))
                        as u32
                } else {
                    c.unsigned_abs() - 1
                });
            }
        }
        let crules = p
            .rules
            .iter()
            .enumerate()
            .map(|(r, rule)| CRule {
                start: ant_start[r],
                end: ant_start[r + 1],
                weight: rule.weight,
                or: rule.connection == Connection::Or,
                need: if rule.connection == Connection::And {
                    rule.antecedents
                        .iter()
                        .enumerate()
                        .filter(|&(_, &t)| t > 0)
                        .map(|(j, &t)| in_off[j] + t as usize - 1)
                        .filter(|&d| d < 64)
                        .fold(0u64, |m, d| m | (1u64 << d))
                } else {
                    0
                },
            })
            .collect();
        Plan {
            deg_input,
            ant,
            key_start,
            keyed,
            unkeyed,
            crules,
            weight: p.rules.iter().map(|r| r.weight).collect(),
            cons,
            n_out,
            n_slots: slot_off,
            points,
            max_agg_fast: p.agg_method == AggMethod::Max,
            outs,
        }
    }

    pub(crate) fn scratch(&self) -> Scratch {
        let max_slots = self.outs.iter().map(|o| o.n_slots).max().unwrap_or(0);
        Scratch {
            degrees: vec![0.0; self.deg_input.len()],
            firing: vec![0.0; self.weight.len()],
            strength: vec![0.0; self.n_slots],
            mu: vec![0.0; self.points],
            active: vec![0; max_slots],
            max_firing: f64::NAN,
        }
    }

    pub(crate) fn eval(&self, p: &FisParts, inputs: &[f64], s: &mut Scratch, outputs: &mut [f64]) {
        assert!(
            s.degrees.len() == self.deg_input.len()
                && s.firing.len() == self.weight.len()
                && s.strength.len() == self.n_slots
                && s.mu.len() == self.points,
            "eval_into: scratch was made by a different system"
        );
        if inputs.iter().any(|x| x.is_nan()) {
            outputs.fill(f64::NAN);
            s.max_firing = f64::NAN;
            return;
        }
        // 1. Fuzzify every input term once.
        let mut d = 0;
        // Bit d set when degree d (< 64) is non-zero.
        let mut nonzero = 0u64;
        for (v, &x) in p.inputs.iter().zip(inputs) {
            for t in &v.terms {
                let m = t.mf.eval(x);
                // NaN only for infinite inputs with degenerate parameters: count it as 0.
                let m = if m.is_nan() { 0.0 } else { m };
                s.degrees[d] = m;
                if d < 64 {
                    nonzero |= u64::from(m != 0.0) << d;
                }
                d += 1;
            }
        }
        // 2. Firing strengths (and, with max aggregation, the strength of every consequent).
        let fast = p.kind == FisType::Mamdani && self.max_agg_fast;
        if fast {
            s.strength.fill(0.0);
        }
        if !fast {
            s.firing.fill(0.0);
        }
        let deg = &s.degrees[..];
        // Rules never visited cannot fire (a 0 degree in a min or a product).
        let mut max_firing = 0.0f64;
        for (d, &m) in deg.iter().enumerate() {
            if m != 0.0 {
                let group = &self.keyed[self.key_start[d] as usize..self.key_start[d + 1] as usize];
                for &r in group {
                    if self.crules[r as usize].need & !nonzero == 0 {
                        let w = self.fire(p, r as usize, deg, fast, &mut s.firing, &mut s.strength);
                        max_firing = if w > max_firing { w } else { max_firing };
                    }
                }
            }
        }
        for &r in &self.unkeyed {
            let w = self.fire(p, r as usize, deg, fast, &mut s.firing, &mut s.strength);
            max_firing = if w > max_firing { w } else { max_firing };
        }
        s.max_firing = max_firing;
        match p.kind {
            FisType::Mamdani => self.mamdani(p, s, outputs),
            FisType::Sugeno => self.sugeno(p, inputs, s, outputs),
        }
    }

    /// Evaluates rule `r`: its firing strength (returned), and (fast path) the consequent
    /// strengths.
    #[inline(always)]
    fn fire(
        &self,
        p: &FisParts,
        r: usize,
        deg: &[f64],
        fast: bool,
        firing: &mut [f64],
        strength: &mut [f64],
    ) -> f64 {
        let cr = self.crules[r];
        let codes = &self.ant[cr.start as usize..cr.end as usize];
        let acc = if cr.or {
            or_fold(p.or_method, codes, deg)
        } else {
            and_fold(p.and_method, codes, deg)
        };
        let w = cr.weight * acc;
        if !fast {
            firing[r] = w;
        } else if w > 0.0 {
            for &c in &self.cons[r * self.n_out..(r + 1) * self.n_out] {
                if c != NONE && w > strength[c as usize] {
                    strength[c as usize] = w;
                }
            }
        }
        w
    }

    fn sugeno(&self, p: &FisParts, inputs: &[f64], s: &Scratch, outputs: &mut [f64]) {
        for (j, (v, y)) in p.outputs.iter().zip(outputs.iter_mut()).enumerate() {
            let mut num = 0.0;
            let mut den = 0.0;
            for (r, &w) in s.firing.iter().enumerate() {
                let c = self.cons[r * self.n_out + j];
                if c == NONE || w == 0.0 {
                    continue;
                }
                let z = v.terms[c as usize].mf.sugeno_value(inputs);
                num += w * z;
                den += w;
            }
            *y = if den == 0.0 {
                v.midpoint()
            } else if p.defuzz_method == DefuzzMethod::Wtsum {
                num
            } else {
                num / den
            };
        }
    }

    fn mamdani(&self, p: &FisParts, s: &mut Scratch, outputs: &mut [f64]) {
        let n = self.points;
        let prod_imp = p.imp_method == ImpMethod::Prod;
        for (jo, (o, y)) in self.outs.iter().zip(outputs.iter_mut()).enumerate() {
            // Union of the supports of the sets that take part.
            let mut lo = usize::MAX;
            let mut hi = 0usize;
            let mut n_active = 0;
            if self.max_agg_fast {
                for &k in &o.used {
                    if s.strength[o.slot_off + k as usize] > 0.0 {
                        let (a, b) = o.span[k as usize];
                        lo = lo.min(a as usize);
                        hi = hi.max(b as usize);
                        s.active[n_active] = k;
                        n_active += 1;
                    }
                }
            } else {
                for (r, &w) in s.firing.iter().enumerate() {
                    let c = self.cons[r * self.n_out + jo];
                    if c != NONE && w != 0.0 {
                        let (a, b) = o.span[c as usize - o.slot_off];
                        if a <= b {
                            lo = lo.min(a as usize);
                            hi = hi.max(b as usize);
                            n_active += 1;
                        }
                    }
                }
            }
            if n_active == 0 || lo > hi {
                *y = o.mid;
                continue;
            }
            let mu = &mut s.mu[lo..=hi];
            mu.fill(0.0);
            if self.max_agg_fast {
                for &k in &s.active[..n_active] {
                    let w = s.strength[o.slot_off + k as usize];
                    let (a, b) = o.span[k as usize];
                    let (a, b) = (a as usize, b as usize);
                    let row = &o.table[k as usize * n + a..=k as usize * n + b];
                    let dst = &mut mu[a - lo..=b - lo];
                    if prod_imp {
                        for (m, &t) in dst.iter_mut().zip(row) {
                            let v = w * t;
                            *m = if v > *m { v } else { *m };
                        }
                    } else {
                        for (m, &t) in dst.iter_mut().zip(row) {
                            let v = if t < w { t } else { w };
                            *m = if v > *m { v } else { *m };
                        }
                    }
                }
            } else {
                for (r, &w) in s.firing.iter().enumerate() {
                    let c = self.cons[r * self.n_out + jo];
                    if c == NONE || w == 0.0 {
                        continue;
                    }
                    let k = c as usize - o.slot_off;
                    let (a, b) = o.span[k];
                    if a > b {
                        continue;
                    }
                    let (a, b) = (a as usize, b as usize);
                    let row = &o.table[k * n + a..=k * n + b];
                    let dst = &mut mu[a - lo..=b - lo];
                    for (m, &t) in dst.iter_mut().zip(row) {
                        let v = if prod_imp {
                            w * t
                        } else if t < w {
                            t
                        } else {
                            w
                        };
                        *m = match p.agg_method {
                            AggMethod::Sum => *m + v,
                            _ => *m + v - *m * v,
                        };
                    }
                }
            }
            *y = defuzz(p.defuzz_method, &o.x[lo..=hi], mu, o.mid);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_is_exact_at_ends_and_middle() {
        let x = linspace(-1.0, 0.3, 101);
        assert_eq!(x.len(), 101);
        assert_eq!(x[0], -1.0);
        assert_eq!(x[100], 0.3);
        assert_eq!(x[50], (-1.0 + 0.3) / 2.0);
        let y = linspace(-2.0, 2.0, 5);
        assert_eq!(y, vec![-2.0, -1.0, 0.0, 1.0, 2.0]);
        assert_eq!(linspace(3.0, 3.0, 4), vec![3.0; 4]);
    }
}
