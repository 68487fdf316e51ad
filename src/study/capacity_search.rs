//! The bracket-then-bisect search for one variant's capacity, independent of how a mass is solved.
//!
//! The entry point here is [`Search`]: ask [`Search::next`] which mass to solve, solve it, tell
//! [`Search::record`] its [`Class`], until `next` says [`Next::Done`].
//!
//! The search keeps the largest liftable mass `L` and the smallest mass above it that is not
//! liftable or where the solver did not converge (`U`):
//! - nothing solved yet: the start mass;
//! - nothing liftable yet: the bottom of the range (then bisect down from the start);
//! - no `U` yet: step up from `L` (the step grows by `growth` after each liftable step), up to the
//!   top of the range;
//! - `U − L > tolerance`: bisect `[L, U]`. A midpoint where the solver did not converge becomes
//!   the new `U`, so the search closes in on `L` with ever shorter warm-started steps;
//! - with a **margin** (a solve's usage of the limit that decides liftability, e.g. the peak
//!   actuator force / limit of a tree plan mapped into actuator space: at most 1 when liftable,
//!   above 1 when not), the next mass is where the margin's secant through `L` and `U` crosses 1,
//!   moved 0.45 tolerance towards the farther end so that one more solve can close the bracket
//!   (safeguarded regula falsi: a plain bisection after two trials that moved the same end, and
//!   never closer than a tenth of the bracket to either end). While stepping up, the secant of
//!   the two largest liftable masses' margins predicts the step (at least 0.95 tolerance, at
//!   most twice the plain one);
//! - `U − L ≤ tolerance`: done if `U` is not liftable, or if `U` is unknown and cannot be retried
//!   (the search ends with the bracket's upper end unknown, [`Resolution::UnknownAbove`]).
//!
//! An unknown mass is retried (before any bisection) when a solved mass at most half as far from
//! it as the start of its last attempt has become available (any solved mass, if the last attempt
//! started from the default guess), at most [`MAX_RETRIES`] times: a solve that failed from a far
//! start often converges from a near one, and a mass that fails from ever closer starts is left
//! unknown.
//!
//! Masses are rounded to a grid of 10^⌊log10(tolerance / 4)⌋ kg (0.01 kg for the default
//! tolerance of 0.25 kg), so that every mass tried is a short decimal.

use serde::{Deserialize, Serialize};

/// Retries of an unknown mass, each from a start at most half as far as the previous one.
pub const MAX_RETRIES: usize = 2;

/// What one solve says about a mass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// Solved, the targets reached, the plan executable.
    Liftable,
    /// Solved (or locally infeasible), but the targets are missed or the plan is not executable.
    NotLiftable,
    /// The solver did not converge: nothing is known about this mass.
    Unknown,
}

/// Why a mass was tried.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The first solve, at the start mass.
    Start,
    /// Stepping up from the largest liftable mass.
    BracketUp,
    /// Nothing liftable yet: the bottom of the range.
    BracketDown,
    /// Halving the bracket.
    Bisect,
    /// A second attempt at an unknown bracket end, from another starting point.
    Retry,
    /// A step towards a mass farther from every solved mass than a solve may start
    /// ([`super::WarmIpm::max_step`]): continuation from the nearest solved plan.
    Ladder,
}

/// How the search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Resolution {
    /// The capacity is bracketed to the tolerance: liftable at the lower end, not liftable at
    /// the upper end.
    Resolved,
    /// The tightest bracket's upper end is a mass where the solver did not converge (also when
    /// retried): the capacity is at least the lower end, and unknown above it.
    UnknownAbove,
    /// Liftable at the top of the mass range: the capacity is at least that.
    RangeTop,
    /// Not liftable at the bottom of the mass range.
    NoneLiftable,
    /// Nothing liftable found, and the solver did not converge at the bottom of the range.
    UnknownBelow,
    /// The solve budget ran out before the bracket closed.
    BudgetExhausted,
}

impl Resolution {
    /// Snake-case name (as serialized).
    pub fn name(self) -> &'static str {
        match self {
            Self::Resolved => "resolved",
            Self::UnknownAbove => "unknown_above",
            Self::RangeTop => "range_top",
            Self::NoneLiftable => "none_liftable",
            Self::UnknownBelow => "unknown_below",
            Self::BudgetExhausted => "budget_exhausted",
        }
    }
}

/// The search's parameters (kg per payload).
#[derive(Clone, Debug, PartialEq)]
pub struct SearchSettings {
    /// Bottom of the mass range.
    pub from: f64,
    /// Top of the mass range (finite).
    pub to: f64,
    /// First mass solved (within `[from, to]`).
    pub start: f64,
    /// Width at which a bracket is closed.
    pub tolerance: f64,
    /// First upward step.
    pub step: f64,
    /// Factor on the step after each liftable upward step.
    pub growth: f64,
    /// At most this many solves.
    pub max_solves: usize,
}

/// What to do next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Next {
    /// Solve this mass.
    Solve {
        /// Mass per payload (kg).
        mass: f64,
        /// Why.
        phase: Phase,
    },
    /// The search is over.
    Done(Resolution),
}

/// The current bracket of the capacity.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Bracket {
    /// Largest liftable mass (kg per payload).
    pub liftable: Option<f64>,
    /// Smallest mass above `liftable` that is not liftable or unknown, with its class.
    pub upper: Option<(f64, Class)>,
}

/// How one solve went, beyond its class.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attempt {
    /// The mass whose plan was the initial guess (`None`: the default guess).
    pub start: Option<f64>,
    /// The solve ended `solved`: its plan can start other solves.
    pub solved: bool,
    /// Usage of the deciding limit (≤ 1 liftable, > 1 not; see the module documentation);
    /// `None` when the variant has none or the solve did not converge.
    pub margin: Option<f64>,
}

/// Per mass tried: its latest class, the distance to the start of its last attempt (kg;
/// infinite for the default guess) and its retries.
#[derive(Clone, Debug)]
struct Tried {
    mass: f64,
    class: Class,
    start_distance: f64,
    retries: usize,
    margin: Option<f64>,
}

/// The state of one variant's search.
#[derive(Clone, Debug)]
pub struct Search {
    s: SearchSettings,
    grid: f64,
    tried: Vec<Tried>,
    /// Masses whose solve ended `solved`.
    solved: Vec<f64>,
    step: f64,
    solves: usize,
    /// Which end of the bracket each bisection-phase solve moved (true: the lower).
    moved_lower: Vec<bool>,
}

impl Search {
    /// A search with nothing tried yet.
    pub fn new(settings: SearchSettings) -> Self {
        let grid = grid(settings.tolerance);
        let step = settings.step;
        Self {
            s: settings,
            grid,
            tried: Vec::new(),
            solved: Vec::new(),
            step,
            solves: 0,
            moved_lower: Vec::new(),
        }
    }

    /// `m` rounded to the search's grid and clamped to the mass range.
    pub fn round(&self, m: f64) -> f64 {
        let r = (m / self.grid).round() * self.grid;
        // Round to a short decimal (the grid is a power of ten).
        let digits = (-self.grid.log10()).max(0.0) as i32;
        let p = 10f64.powi(digits);
        ((r * p).round() / p).clamp(self.s.from, self.s.to)
    }

    fn classes(&self) -> impl Iterator<Item = (f64, Class)> + '_ {
        self.tried.iter().map(|t| (t.mass, t.class))
    }

    /// The distance from `mass` to the nearest solved mass (infinite if none).
    fn nearest_solved(&self, mass: f64) -> f64 {
        self.solved.iter().map(|&m| (m - mass).abs()).fold(f64::INFINITY, f64::min)
    }

    /// Whether the unknown `mass` may be retried now (see the module documentation).
    fn can_retry(&self, mass: f64) -> bool {
        let Some(t) = self.tried.iter().find(|t| same(t.mass, mass)) else { return false };
        let near = self.nearest_solved(mass);
        t.retries < MAX_RETRIES
            && near.is_finite()
            && (t.start_distance.is_infinite() || near <= 0.5 * t.start_distance + 1e-9)
    }

    /// The bracket after the solves recorded so far.
    pub fn bracket(&self) -> Bracket {
        let liftable = self
            .classes()
            .filter(|(_, c)| *c == Class::Liftable)
            .map(|(m, _)| m)
            .fold(None, |a: Option<f64>, m| Some(a.map_or(m, |a| a.max(m))));
        let above = |m: f64| liftable.is_none_or(|l| m > l);
        let upper = self.classes().filter(|&(m, c)| c != Class::Liftable && above(m)).fold(
            None,
            |a: Option<(f64, Class)>, (m, c)| match a {
                Some((am, _)) if am <= m => a,
                _ => Some((m, c)),
            },
        );
        Bracket { liftable, upper }
    }

    /// Masses where the solver did not converge, between the bracket's ends.
    pub fn unknown_inside(&self) -> Vec<f64> {
        let b = self.bracket();
        let lo = b.liftable.unwrap_or(f64::NEG_INFINITY);
        let hi = self
            .classes()
            .filter(|&(m, c)| c == Class::NotLiftable && m > lo)
            .map(|(m, _)| m)
            .fold(f64::INFINITY, f64::min);
        let mut u: Vec<f64> = self
            .classes()
            .filter(|&(m, c)| c == Class::Unknown && m > lo && m < hi)
            .map(|(m, _)| m)
            .collect();
        u.sort_by(f64::total_cmp);
        u
    }

    /// The next mass to solve, or how the search ended.
    pub fn next(&self) -> Next {
        if self.solves >= self.s.max_solves {
            return Next::Done(Resolution::BudgetExhausted);
        }
        if self.tried.is_empty() {
            return Next::Solve { mass: self.round(self.s.start), phase: Phase::Start };
        }
        let b = self.bracket();
        let Some(lo) = b.liftable else {
            // Nothing liftable: the lowest mass tried is not liftable or unknown.
            let (lowest, class) =
                self.classes()
                    .fold((f64::INFINITY, Class::Unknown), |a, t| if t.0 < a.0 { t } else { a });
            if class == Class::Unknown && self.can_retry(lowest) {
                return Next::Solve { mass: lowest, phase: Phase::Retry };
            }
            if lowest > self.s.from + 0.5 * self.grid {
                return Next::Solve { mass: self.s.from, phase: Phase::BracketDown };
            }
            return match class {
                Class::Unknown => Next::Done(Resolution::UnknownBelow),
                _ => Next::Done(Resolution::NoneLiftable),
            };
        };
        match b.upper {
            None if lo >= self.s.to - 0.5 * self.grid => Next::Done(Resolution::RangeTop),
            None => Next::Solve { mass: self.step_up(lo), phase: Phase::BracketUp },
            Some((hi, Class::Unknown)) if self.can_retry(hi) => {
                Next::Solve { mass: hi, phase: Phase::Retry }
            }
            Some((hi, class)) if hi - lo <= self.s.tolerance + 1e-9 * self.grid => match class {
                Class::Unknown => Next::Done(Resolution::UnknownAbove),
                _ => Next::Done(Resolution::Resolved),
            },
            Some((hi, _)) => Next::Solve { mass: self.inside(lo, hi), phase: Phase::Bisect },
        }
    }

    /// The margin recorded at `mass`.
    fn margin(&self, mass: f64) -> Option<f64> {
        self.tried.iter().find(|t| same(t.mass, mass)).and_then(|t| t.margin)
    }

    /// The next mass above the largest liftable `lo`: the plain step, or where the secant of
    /// the two largest liftable masses' margins crosses 1 plus 0.45 tolerance (at least 0.95
    /// tolerance above `lo`, so that a step that is not liftable closes the bracket, at most
    /// twice the plain step).
    fn step_up(&self, lo: f64) -> f64 {
        let plain = lo + self.step;
        let mut lifted: Vec<(f64, f64)> = self
            .tried
            .iter()
            .filter(|t| t.class == Class::Liftable)
            .filter_map(|t| t.margin.map(|r| (t.mass, r)))
            .collect();
        lifted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let predicted = match lifted.as_slice() {
            [.., (m1, r1), (m2, r2)] if r2 > r1 && m2 > m1 => {
                let root = m2 + (1.0 - r2) * (m2 - m1) / (r2 - r1);
                Some((root + 0.45 * self.s.tolerance).clamp(
                    lo + 0.95 * self.s.tolerance,
                    (lo + 2.0 * self.step).max(lo + 0.95 * self.s.tolerance),
                ))
            }
            _ => None,
        };
        self.round(predicted.unwrap_or(plain))
    }

    /// The next mass inside the bracket `(lo, hi)`: the margin's secant (see the module
    /// documentation) or the midpoint.
    fn inside(&self, lo: f64, hi: f64) -> f64 {
        let mid = 0.5 * (lo + hi);
        let stalled = matches!(self.moved_lower.as_slice(), [.., a, b] if a == b);
        let secant = match (self.margin(lo), self.margin(hi)) {
            (Some(rl), Some(rh)) if !stalled && rl <= 1.0 && rh > 1.0 => {
                let root = lo + (1.0 - rl) * (hi - lo) / (rh - rl);
                let shift = 0.45 * self.s.tolerance;
                let toward = if root - lo > hi - root { root - shift } else { root + shift };
                let guard = 0.1 * (hi - lo);
                Some(toward.clamp(lo + guard, hi - guard))
            }
            _ => None,
        };
        let m = self.round(secant.unwrap_or(mid));
        // The grid is finer than a quarter of the tolerance: a midpoint is inside; a secant
        // point rounded onto an end falls back to the midpoint.
        if m > lo && m < hi {
            m
        } else {
            self.round(mid)
        }
    }

    /// Records the outcome of a solve at `mass`.
    pub fn record(&mut self, mass: f64, phase: Phase, class: Class, attempt: Attempt) {
        self.solves += 1;
        if phase == Phase::BracketUp && class == Class::Liftable {
            self.step *= self.s.growth;
        }
        if attempt.solved {
            self.solved.push(mass);
        }
        if phase == Phase::Bisect && class != Class::Unknown {
            self.moved_lower.push(class == Class::Liftable);
        }
        let margin = if attempt.solved { attempt.margin } else { None };
        let start_distance = attempt.start.map_or(f64::INFINITY, |m| (m - mass).abs());
        match self.tried.iter_mut().find(|t| same(t.mass, mass)) {
            Some(t) => {
                t.class = class;
                t.start_distance = start_distance;
                t.margin = margin;
                t.retries += usize::from(phase == Phase::Retry);
            }
            None => self.tried.push(Tried { mass, class, start_distance, retries: 0, margin }),
        }
    }

    /// The mass to solve instead of `mass` (asked in `phase`) when solves may start at most
    /// `reach` kg from a solved mass and `near` is the nearest: `mass` itself within the reach;
    /// else a ladder step from `near` towards `mass`, as long as the reach (on the grid, not
    /// beyond it), if that mass has not been tried ([`Phase::Ladder`]). Not for
    /// [`Phase::BracketDown`] (the bottom of the range is solved directly).
    pub fn ladder(&self, mass: f64, phase: Phase, near: f64, reach: f64) -> (f64, Phase) {
        if phase == Phase::BracketDown || (mass - near).abs() <= reach + 1e-9 {
            return (mass, phase);
        }
        // Half a grid step short, so that rounding keeps the rung within the reach.
        let step = (reach - 0.5 * self.grid).max(0.0).copysign(mass - near);
        let rung = self.round(near + step);
        let between = (rung - near) * (mass - rung) > 0.0;
        if between && self.class(rung).is_none() {
            (rung, Phase::Ladder)
        } else {
            (mass, phase)
        }
    }

    /// The grid the masses are rounded to (kg).
    pub fn grid(&self) -> f64 {
        self.grid
    }

    /// Solves recorded so far.
    pub fn solves(&self) -> usize {
        self.solves
    }

    /// The class recorded at `mass`, if tried.
    pub fn class(&self, mass: f64) -> Option<Class> {
        self.classes().find(|(m, _)| same(*m, mass)).map(|(_, c)| c)
    }
}

/// The grid masses are rounded to for a search of `tolerance` (kg): 10^⌊log10(tolerance / 4)⌋.
pub fn grid(tolerance: f64) -> f64 {
    10f64.powf((tolerance / 4.0).log10().floor())
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> SearchSettings {
        SearchSettings {
            from: 0.0,
            to: 200.0,
            start: 7.5,
            tolerance: 0.25,
            step: 2.5,
            growth: 1.5,
            max_solves: 40,
        }
    }

    /// Runs a search against `oracle(mass, distance to the start)` (each solve starting from
    /// the nearest mass solved before, as the capacity driver does; every mass not unknown counts
    /// as solved) and returns (resolution, bracket, masses tried).
    fn run(
        s: SearchSettings,
        oracle: impl Fn(f64, f64) -> Class,
    ) -> (Resolution, Bracket, Vec<f64>) {
        let mut search = Search::new(s);
        let mut masses = Vec::new();
        let mut solved: Vec<f64> = Vec::new();
        loop {
            match search.next() {
                Next::Done(r) => return (r, search.bracket(), masses),
                Next::Solve { mass, phase } => {
                    let start = solved
                        .iter()
                        .copied()
                        .min_by(|a, b| (a - mass).abs().total_cmp(&(b - mass).abs()));
                    let class = oracle(mass, start.map_or(f64::INFINITY, |m| (m - mass).abs()));
                    masses.push(mass);
                    let done = class != Class::Unknown;
                    if done {
                        solved.push(mass);
                    }
                    search.record(
                        mass,
                        phase,
                        class,
                        Attempt { start, solved: done, margin: None },
                    );
                }
            }
        }
    }

    fn threshold(cap: f64) -> impl Fn(f64, f64) -> Class {
        move |m, _| if m <= cap { Class::Liftable } else { Class::NotLiftable }
    }

    #[test]
    fn brackets_up_then_bisects_to_the_tolerance() {
        for cap in [8.0, 13.37, 31.9, 77.7] {
            let (r, b, masses) = run(settings(), threshold(cap));
            assert_eq!(r, Resolution::Resolved, "cap {cap}");
            let (lo, (hi, c)) = (b.liftable.unwrap(), b.upper.unwrap());
            assert_eq!(c, Class::NotLiftable);
            assert!(lo <= cap && cap < hi && hi - lo <= 0.25 + 1e-12, "cap {cap}: [{lo}, {hi}]");
            assert!(masses.len() <= 20, "cap {cap}: {} solves: {masses:?}", masses.len());
            // Every mass is on the 0.01 kg grid.
            assert!(masses.iter().all(|m| ((m * 100.0).round() - m * 100.0).abs() < 1e-9));
        }
    }

    #[test]
    fn start_not_liftable_searches_down_to_the_bottom_of_the_range() {
        let (r, b, masses) = run(settings(), threshold(3.3));
        assert_eq!(masses[..2], [7.5, 0.0]);
        assert_eq!(r, Resolution::Resolved);
        let (lo, (hi, _)) = (b.liftable.unwrap(), b.upper.unwrap());
        assert!(lo <= 3.3 && 3.3 < hi && hi - lo <= 0.25);
        let (r, b, _) = run(settings(), threshold(-1.0));
        assert_eq!(r, Resolution::NoneLiftable);
        assert_eq!(b.liftable, None);
    }

    #[test]
    fn liftable_at_the_top_of_the_range_says_so() {
        let s = SearchSettings { to: 20.0, ..settings() };
        let (r, b, masses) = run(s, threshold(100.0));
        assert_eq!(r, Resolution::RangeTop);
        assert_eq!(b.liftable, Some(20.0));
        assert_eq!(masses.last(), Some(&20.0));
    }

    /// Above 12 kg the solver never converges (unknown), at 30 kg it says not liftable: the
    /// search closes in on 12 from below and ends with the upper end unknown, never claiming a
    /// boundary it has not seen, and no mass is tried more than 1 + MAX_RETRIES times.
    #[test]
    fn unknown_masses_are_neither_liftable_nor_infeasible() {
        let oracle = |m: f64, _| match m {
            m if m <= 12.0 => Class::Liftable,
            m if m < 30.0 => Class::Unknown,
            _ => Class::NotLiftable,
        };
        let (r, b, masses) = run(settings(), oracle);
        assert_eq!(r, Resolution::UnknownAbove);
        let (lo, (hi, c)) = (b.liftable.unwrap(), b.upper.unwrap());
        assert_eq!(c, Class::Unknown);
        assert!(lo <= 12.0 && hi > 12.0 && hi - lo <= 0.25, "[{lo}, {hi}]");
        for m in &masses {
            let n = masses.iter().filter(|&&x| same(x, *m)).count();
            assert!(n <= 1 + MAX_RETRIES, "{m} kg tried {n} times: {masses:?}");
        }
        assert!(masses.len() <= 30, "{} solves: {masses:?}", masses.len());
    }

    /// Solves converge only from starts within 3 kg (or from the default guess below 10 kg): a
    /// mass that fails from a far start is retried as soon as a start at most half as far is
    /// solved, so the search climbs to the capacity (40 kg) instead of stopping at the first far
    /// step that failed.
    #[test]
    fn an_unknown_mass_is_retried_from_a_nearer_start() {
        let oracle = |m: f64, d: f64| match (m, d) {
            (m, d) if d.is_infinite() && m <= 10.0 => Class::Liftable,
            (_, d) if d > 3.0 => Class::Unknown,
            (m, _) if m <= 40.0 => Class::Liftable,
            _ => Class::NotLiftable,
        };
        let (r, b, masses) = run(settings(), oracle);
        assert_eq!(r, Resolution::Resolved, "{masses:?}");
        let (lo, (hi, c)) = (b.liftable.unwrap(), b.upper.unwrap());
        assert_eq!(c, Class::NotLiftable);
        assert!(lo <= 40.0 && 40.0 < hi && hi - lo <= 0.25, "[{lo}, {hi}]");
    }

    /// Solves converge only from starts within 5 % of the start's mass (or from the default
    /// guess at the start mass): with the ladder ([`Search::ladder`]) every solve starts within
    /// that reach of a solved mass, none is unknown, and the search still brackets the
    /// capacity (120 kg) to the tolerance, climbing from 40 kg in ladder steps.
    #[test]
    fn the_ladder_keeps_every_start_within_reach() {
        let reach = |m: f64| (0.05 * m).max(0.25);
        let s =
            SearchSettings { to: 1000.0, start: 40.0, step: 13.3, max_solves: 100, ..settings() };
        let mut search = Search::new(s);
        let mut solved: Vec<f64> = Vec::new();
        let mut ladders = 0;
        let resolution = loop {
            let (mass, phase) = match search.next() {
                Next::Done(r) => break r,
                Next::Solve { mass, phase } => (mass, phase),
            };
            let near =
                solved.iter().copied().min_by(|a, b| (a - mass).abs().total_cmp(&(b - mass).abs()));
            let (mass, phase) = match near {
                Some(n) => search.ladder(mass, phase, n, reach(n)),
                None => (mass, phase),
            };
            ladders += usize::from(phase == Phase::Ladder);
            let start =
                solved.iter().copied().min_by(|a, b| (a - mass).abs().total_cmp(&(b - mass).abs()));
            if let Some(n) = start {
                assert!((mass - n).abs() <= reach(n) + 1e-9, "{mass} kg from {n} kg");
            }
            let class = if mass <= 120.0 { Class::Liftable } else { Class::NotLiftable };
            solved.push(mass);
            search.record(mass, phase, class, Attempt { start, solved: true, margin: None });
        };
        assert_eq!(resolution, Resolution::Resolved, "{solved:?}");
        let b = search.bracket();
        let (lo, (hi, _)) = (b.liftable.unwrap(), b.upper.unwrap());
        assert!(lo <= 120.0 && 120.0 < hi && hi - lo <= 0.25 + 1e-12, "[{lo}, {hi}]");
        assert!(ladders > 10, "{ladders} ladder solves: {solved:?}");
    }

    /// Runs a search whose every solve converges, liftable where `margin(mass) <= 1`, with the
    /// margin recorded; returns (resolution, bracket, masses tried).
    fn run_with_margin(
        s: SearchSettings,
        margin: impl Fn(f64) -> f64,
    ) -> (Resolution, Bracket, Vec<f64>) {
        let mut search = Search::new(s);
        let mut masses = Vec::new();
        loop {
            match search.next() {
                Next::Done(r) => return (r, search.bracket(), masses),
                Next::Solve { mass, phase } => {
                    let r = margin(mass);
                    let class = if r <= 1.0 { Class::Liftable } else { Class::NotLiftable };
                    masses.push(mass);
                    let attempt = Attempt { start: None, solved: true, margin: Some(r) };
                    search.record(mass, phase, class, attempt);
                }
            }
        }
    }

    /// With the margin (the tree plans' peak force / limit, nearly affine in the mass), the
    /// secant closes the bracket on the true boundary in fewer solves than bisection, for
    /// affine, concave and convex margins, and never claims a wrong bracket.
    #[test]
    fn the_margin_secant_brackets_with_fewer_solves() {
        type Margin = Box<dyn Fn(f64) -> f64>;
        let margins: [(&str, Margin); 4] = [
            ("affine, capacity 15.17", Box::new(|m| 0.5 + (1.0 - 0.5) * m / 15.17)),
            ("concave, capacity 6.7", Box::new(|m| 0.645 + 0.355 * (m / 6.7).sqrt())),
            ("convex, capacity 12.0", Box::new(|m| 0.6 + 0.4 * (m / 12.0).powi(3))),
            ("steep near 40.3", Box::new(|m| 0.9 + 0.1 * (m / 40.3).powi(8))),
        ];
        for (name, margin) in margins {
            let root = bisect_root(&margin);
            let (r, b, with) = run_with_margin(settings(), &margin);
            assert_eq!(r, Resolution::Resolved, "{name}: {with:?}");
            let (lo, (hi, _)) = (b.liftable.unwrap(), b.upper.unwrap());
            assert!(lo <= root && root < hi && hi - lo <= 0.25 + 1e-12, "{name}: [{lo}, {hi}]");
            let (_, _, without) = run(settings(), threshold(root));
            assert!(
                with.len() < without.len(),
                "{name}: {} solves with the margin ({with:?}), {} without ({without:?})",
                with.len(),
                without.len()
            );
        }
    }

    /// The mass where an increasing `margin` crosses 1 (bisection to 1e-12).
    fn bisect_root(margin: &dyn Fn(f64) -> f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 200.0);
        while hi - lo > 1e-12 {
            let mid = 0.5 * (lo + hi);
            if margin(mid) <= 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    #[test]
    fn the_solve_budget_ends_the_search() {
        let s = SearchSettings { max_solves: 3, ..settings() };
        let (r, _, masses) = run(s, threshold(50.0));
        assert_eq!(r, Resolution::BudgetExhausted);
        assert_eq!(masses.len(), 3);
    }
}
