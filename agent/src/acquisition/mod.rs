//! Acquisition strategies: where to grasp next, given a Beta posterior at every candidate.
//!
//! Every strategy implements [`Acquisition`]: it sees the candidates' posteriors, the number
//! of trials made so far and a seeded generator, and returns the index of one candidate. Ties
//! (for example every candidate at the prior before any data) are broken uniformly at random by
//! that generator, never by position, so no strategy prefers the top-left of the image.
//! [`StrategySpec`] is the serialisable name-plus-parameters form used in configs and on the
//! CLI (`random`, `greedy`, `thompson`, `ucb`, `bayes-ucb`, `max-variance`, `epsilon-greedy`).

mod bayes_ucb;
mod epsilon_greedy;
mod greedy;
mod max_variance;
mod random;
mod thompson;
mod ucb;

pub use bayes_ucb::BayesUcb;
pub use epsilon_greedy::EpsilonGreedy;
pub use greedy::Greedy;
pub use max_variance::MaxVariance;
pub use random::Random;
pub use thompson::Thompson;
pub use ucb::Ucb;

use afford_env::Action;
use afford_learner::Posterior;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{AgentError, Result, check_range};

/// A rule that picks one candidate from their posteriors.
pub trait Acquisition: Send + Sync + std::fmt::Debug {
    /// The strategy's CLI name.
    fn name(&self) -> &'static str;

    /// The index of the chosen candidate among `posteriors`, after `trial` trials, drawing any
    /// randomness (samples, coin flips, tie-breaks) from `rng`. Errors on an empty slice.
    fn choose(&self, posteriors: &[Posterior], trial: usize, rng: &mut dyn Rng) -> Result<usize>;

    /// [`Acquisition::choose`] for a strategy that also looks at where the candidates are
    /// (`candidates[i]` is the grasp, pixel and yaw, of `posteriors[i]`), as one written in
    /// Python may; the built-in strategies see posteriors only, so by default this is `choose`.
    fn choose_at(
        &self,
        posteriors: &[Posterior],
        candidates: &[Action],
        trial: usize,
        rng: &mut dyn Rng,
    ) -> Result<usize> {
        let _ = candidates;
        self.choose(posteriors, trial, rng)
    }

    /// Whether the strategy is Thompson sampling, which a model with a joint posterior serves
    /// exactly: one draw of the model's parameters per decision, the candidate of the largest
    /// drawn success probability chosen (see [`crate::explorer::decide`]).
    fn is_thompson(&self) -> bool {
        false
    }

    /// Whether the choices of a batch are independent: each world's own draw from the same
    /// posteriors (Thompson's samples, random's picks), with no fantasised outcomes between
    /// them (see [`crate::batch`]).
    fn chooses_independently(&self) -> bool {
        false
    }
}

/// The default κ of [`Ucb`].
pub const DEFAULT_KAPPA: f64 = 2.0;
/// The default ε of [`EpsilonGreedy`].
pub const DEFAULT_EPSILON: f64 = 0.1;

fn default_kappa() -> f64 {
    DEFAULT_KAPPA
}

fn default_epsilon() -> f64 {
    DEFAULT_EPSILON
}

/// A strategy by name with its parameters, as written in a config (`[strategy]`, key `name`).
/// Unknown keys are refused, for every strategy (see [`StrategySpecFile`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case", from = "StrategySpecFile")]
pub enum StrategySpec {
    /// [`Random`].
    Random,
    /// [`Greedy`].
    Greedy,
    /// [`Thompson`].
    Thompson,
    /// [`Ucb`] with its κ.
    Ucb {
        /// Weight of the posterior standard deviation (default 2).
        #[serde(default = "default_kappa")]
        kappa: f64,
    },
    /// [`BayesUcb`].
    BayesUcb,
    /// [`MaxVariance`].
    MaxVariance,
    /// [`EpsilonGreedy`] with its ε.
    EpsilonGreedy {
        /// Probability of a uniformly random choice (default 0.1).
        #[serde(default = "default_epsilon")]
        epsilon: f64,
    },
}

/// [`StrategySpec`] as read from a file. serde ignores `deny_unknown_fields` on the unit
/// variants of an internally tagged enum (`kappa` on thompson would be dropped), so every
/// variant here refuses keys it does not know: those with parameters as struct variants, those
/// without through [`NoParameters`].
#[derive(Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case", deny_unknown_fields)]
enum StrategySpecFile {
    Random(NoParameters),
    Greedy(NoParameters),
    Thompson(NoParameters),
    Ucb {
        #[serde(default = "default_kappa")]
        kappa: f64,
    },
    BayesUcb(NoParameters),
    MaxVariance(NoParameters),
    EpsilonGreedy {
        #[serde(default = "default_epsilon")]
        epsilon: f64,
    },
}

/// The body of a strategy without parameters: any key beside `name` is refused as unknown,
/// saying that the strategy takes none (serde's own words for an empty struct variant,
/// "there are no fields", read oddly in a config).
struct NoParameters;

impl<'de> Deserialize<'de> for NoParameters {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Keys;
        impl<'de> serde::de::Visitor<'de> for Keys {
            type Value = NoParameters;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a strategy without parameters")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<NoParameters, A::Error> {
                match map.next_key::<String>()? {
                    Some(key) => Err(serde::de::Error::custom(format!(
                        "unknown field `{key}`: this strategy takes no parameters"
                    ))),
                    None => Ok(NoParameters),
                }
            }
        }
        d.deserialize_map(Keys)
    }
}

impl From<StrategySpecFile> for StrategySpec {
    fn from(file: StrategySpecFile) -> Self {
        match file {
            StrategySpecFile::Random(NoParameters) => Self::Random,
            StrategySpecFile::Greedy(NoParameters) => Self::Greedy,
            StrategySpecFile::Thompson(NoParameters) => Self::Thompson,
            StrategySpecFile::Ucb { kappa } => Self::Ucb { kappa },
            StrategySpecFile::BayesUcb(NoParameters) => Self::BayesUcb,
            StrategySpecFile::MaxVariance(NoParameters) => Self::MaxVariance,
            StrategySpecFile::EpsilonGreedy { epsilon } => Self::EpsilonGreedy { epsilon },
        }
    }
}

impl StrategySpec {
    /// Every strategy's CLI name, in documentation order.
    pub const KNOWN: [&'static str; 7] = [
        "random",
        "greedy",
        "thompson",
        "ucb",
        "bayes-ucb",
        "max-variance",
        "epsilon-greedy",
    ];

    /// The strategy called `name`, with its default parameters; an unknown name is an error
    /// that lists the known ones.
    pub fn from_name(name: &str) -> Result<Self> {
        Ok(match name {
            "random" => Self::Random,
            "greedy" => Self::Greedy,
            "thompson" => Self::Thompson,
            "ucb" => Self::Ucb {
                kappa: DEFAULT_KAPPA,
            },
            "bayes-ucb" => Self::BayesUcb,
            "max-variance" => Self::MaxVariance,
            "epsilon-greedy" => Self::EpsilonGreedy {
                epsilon: DEFAULT_EPSILON,
            },
            _ => {
                return Err(AgentError::UnknownStrategy {
                    name: name.to_string(),
                    known: Self::KNOWN.join(", "),
                });
            }
        })
    }

    /// The CLI name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Greedy => "greedy",
            Self::Thompson => "thompson",
            Self::Ucb { .. } => "ucb",
            Self::BayesUcb => "bayes-ucb",
            Self::MaxVariance => "max-variance",
            Self::EpsilonGreedy { .. } => "epsilon-greedy",
        }
    }

    /// Checks the parameters: κ finite and ≥ 0, ε in [0, 1].
    pub fn check(&self) -> Result<()> {
        match *self {
            Self::Ucb { kappa } => check_range("strategy.kappa", kappa, 0.0, f64::MAX),
            Self::EpsilonGreedy { epsilon } => check_range("strategy.epsilon", epsilon, 0.0, 1.0),
            _ => Ok(()),
        }
    }

    /// The strategy itself, after [`StrategySpec::check`].
    pub fn build(&self) -> Result<Box<dyn Acquisition>> {
        self.check()?;
        Ok(match *self {
            Self::Random => Box::new(Random),
            Self::Greedy => Box::new(Greedy),
            Self::Thompson => Box::new(Thompson),
            Self::Ucb { kappa } => Box::new(Ucb { kappa }),
            Self::BayesUcb => Box::new(BayesUcb),
            Self::MaxVariance => Box::new(MaxVariance),
            Self::EpsilonGreedy { epsilon } => Box::new(EpsilonGreedy { epsilon }),
        })
    }
}

/// The index of the largest score, ties broken uniformly by `rng` (reservoir sampling over the
/// tied maxima, so `rng` is only drawn from when a tie occurs); NaN scores never win.
pub(crate) fn argmax<I>(scores: I, rng: &mut dyn Rng) -> Result<usize>
where
    I: IntoIterator<Item = f64>,
{
    let mut best: Option<(usize, f64)> = None;
    let mut tied = 0u64;
    for (i, s) in scores.into_iter().enumerate() {
        match best {
            _ if s.is_nan() => {}
            None => {
                best = Some((i, s));
                tied = 1;
            }
            Some((_, b)) if s > b => {
                best = Some((i, s));
                tied = 1;
            }
            Some((_, b)) if s == b => {
                tied += 1;
                if rng.random_range(0..tied) == 0 {
                    best = Some((i, s));
                }
            }
            Some(_) => {}
        }
    }
    best.map(|(i, _)| i).ok_or(AgentError::NoCandidates)
}

/// A uniformly random index below `n`.
pub(crate) fn uniform(n: usize, rng: &mut dyn Rng) -> Result<usize> {
    if n == 0 {
        Err(AgentError::NoCandidates)
    } else {
        Ok(rng.random_range(0..n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::ChaCha12Rng;

    #[test]
    fn argmax_breaks_ties_uniformly() {
        let mut rng = ChaCha12Rng::seed_from_u64(1);
        let mut counts = [0usize; 3];
        for _ in 0..3000 {
            let i = argmax([1.0, 1.0, 1.0], &mut rng).unwrap();
            counts[i] += 1;
        }
        for c in counts {
            assert!((800..1200).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn argmax_skips_nan_and_refuses_empty() {
        let mut rng = ChaCha12Rng::seed_from_u64(1);
        assert_eq!(argmax([f64::NAN, 0.2, 0.1], &mut rng).unwrap(), 1);
        assert!(argmax(std::iter::empty(), &mut rng).is_err());
        assert!(argmax([f64::NAN], &mut rng).is_err());
    }

    #[test]
    fn names_round_trip_and_unknown_lists_known() {
        for name in StrategySpec::KNOWN {
            assert_eq!(StrategySpec::from_name(name).unwrap().name(), name);
        }
        let err = StrategySpec::from_name("softmax").unwrap_err().to_string();
        assert!(
            err.contains("softmax") && err.contains("bayes-ucb"),
            "{err}"
        );
    }

    #[test]
    fn a_bound_of_f64_max_is_printed_readably() {
        let err = StrategySpec::Ucb { kappa: -1.0 }.check().unwrap_err();
        let text = err.to_string();
        assert!(text.contains("[0, 1.7976931348623157e308]"), "{text}");
    }

    #[test]
    fn spec_serialises_with_its_name_tag() {
        let spec = StrategySpec::Ucb { kappa: 3.0 };
        let json = serde_json::to_string(&spec).unwrap();
        assert_eq!(json, r#"{"name":"ucb","kappa":3.0}"#);
        let back: StrategySpec = serde_json::from_str(r#"{"name":"ucb"}"#).unwrap();
        assert_eq!(back, StrategySpec::Ucb { kappa: 2.0 });
        assert!(serde_json::from_str::<StrategySpec>(r#"{"name":"ucb","kapa":1}"#).is_err());
        for text in [
            r#"{"name":"thompson","kappa":1}"#,
            r#"{"name":"random","foo":"bar"}"#,
        ] {
            let err = serde_json::from_str::<StrategySpec>(text).unwrap_err();
            assert!(err.to_string().contains("unknown field"), "{text}: {err}");
            assert!(
                err.to_string().contains("takes no parameters"),
                "{text}: {err}"
            );
        }
        let bare: StrategySpec = serde_json::from_str(r#"{"name":"thompson"}"#).unwrap();
        assert_eq!(bare, StrategySpec::Thompson);
        for name in StrategySpec::KNOWN {
            let spec = StrategySpec::from_name(name).unwrap();
            let back: StrategySpec =
                serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
            assert_eq!(back, spec);
        }
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(StrategySpec::Ucb { kappa: -1.0 }.build().is_err());
        assert!(
            StrategySpec::EpsilonGreedy { epsilon: 1.5 }
                .build()
                .is_err()
        );
        assert!(StrategySpec::EpsilonGreedy { epsilon: 0.5 }.build().is_ok());
    }
}
