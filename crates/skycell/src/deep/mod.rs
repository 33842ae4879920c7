//! The deep multi-agent learners `ippo` and `mappo`: what they observe
//! ([`features`], always built) and their PPO training on candle
//! (`ppo`, with the `deep` feature).

pub mod features;
#[cfg(feature = "deep")]
pub mod ppo;
