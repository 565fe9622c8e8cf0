//! The learners the harness compares, by name: the one type every part of the harness (the
//! command line, run files, summaries, figures) names a learner with, so that a name no learner
//! has is refused where it enters (a flag, a file) and adding a learner is a variant whose
//! every use the compiler points to.

use serde::{Deserialize, Serialize};

/// A learner the harness knows, spelled as `--learners`, `--set`, run files and summaries
/// spell it (`bc`, `gcl`, `gail`, `ebgail`, `ebgail-paper`, `gail-logit`). Ordered as results
/// are shown, [`LearnerName::ALL`].
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum LearnerName {
    /// Behavioural cloning.
    Bc,
    /// Guided cost learning.
    Gcl,
    /// GAIL.
    Gail,
    /// EB-GAIL.
    Ebgail,
    /// EB-GAIL with the paper's reward `-D`.
    EbgailPaper,
    /// GAIL with the sign-neutral logit reward.
    GailLogit,
}

impl LearnerName {
    /// Every learner, in the order results are shown (the order of the variants, so sorting
    /// by name sorts this way).
    pub const ALL: [LearnerName; 6] = [
        LearnerName::Bc,
        LearnerName::Gcl,
        LearnerName::Gail,
        LearnerName::Ebgail,
        LearnerName::EbgailPaper,
        LearnerName::GailLogit,
    ];

    /// The learners a sweep runs when `--learners` is not given: the paper's four.
    pub const DEFAULT: [LearnerName; 4] = [
        LearnerName::Bc,
        LearnerName::Gcl,
        LearnerName::Gail,
        LearnerName::Ebgail,
    ];

    /// The name as flags and files spell it.
    pub fn as_str(self) -> &'static str {
        match self {
            LearnerName::Bc => "bc",
            LearnerName::Gcl => "gcl",
            LearnerName::Gail => "gail",
            LearnerName::Ebgail => "ebgail",
            LearnerName::EbgailPaper => "ebgail-paper",
            LearnerName::GailLogit => "gail-logit",
        }
    }

    /// The name as the paper writes it, for figure legends. The two variants of GAIL and
    /// EB-GAIL are not the paper's learners and keep their flag names.
    pub fn display_name(self) -> &'static str {
        match self {
            LearnerName::Bc => "BC",
            LearnerName::Gcl => "GCL",
            LearnerName::Gail => "GAIL",
            LearnerName::Ebgail => "EB-GAIL",
            LearnerName::EbgailPaper => "ebgail-paper",
            LearnerName::GailLogit => "gail-logit",
        }
    }

    /// The learner's colour in every figure, whatever the order of `--learners` (seaborn's
    /// "deep" palette, in the order of [`LearnerName::ALL`]).
    pub fn color(self) -> &'static str {
        match self {
            LearnerName::Bc => "#4c72b0",
            LearnerName::Gcl => "#dd8452",
            LearnerName::Gail => "#55a868",
            LearnerName::Ebgail => "#c44e52",
            LearnerName::EbgailPaper => "#8172b3",
            LearnerName::GailLogit => "#937860",
        }
    }

    /// Whether the learner spends the environment budget: BC learns from the demonstrations
    /// alone, so its cost is per run rather than per step.
    pub fn takes_env_steps(self) -> bool {
        match self {
            LearnerName::Bc => false,
            LearnerName::Gcl
            | LearnerName::Gail
            | LearnerName::Ebgail
            | LearnerName::EbgailPaper
            | LearnerName::GailLogit => true,
        }
    }
}

impl std::fmt::Display for LearnerName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // `pad`, not `write_str`: the tables print names in columns (`{:<8}`).
        f.pad(self.as_str())
    }
}

impl std::str::FromStr for LearnerName {
    type Err = anyhow::Error;

    /// # Errors
    /// A name no learner has, listing the valid ones.
    fn from_str(text: &str) -> anyhow::Result<Self> {
        LearnerName::ALL
            .into_iter()
            .find(|n| n.as_str() == text)
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "unknown learner `{text}`; valid learners: {}",
                    joined(&LearnerName::ALL, ", ")
                )
            })
    }
}

/// `names` as flags spell them, separated by `separator`.
pub fn joined(names: &[LearnerName], separator: &str) -> String {
    names
        .iter()
        .map(|n| n.as_str())
        .collect::<Vec<_>>()
        .join(separator)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn every_spelling_of_a_learner_s_name_is_the_one_files_use() {
        assert_eq!(LearnerName::value_variants(), LearnerName::ALL);
        let spelled: Vec<&str> = LearnerName::ALL.iter().map(|n| n.as_str()).collect();
        assert_eq!(
            spelled,
            ["bc", "gcl", "gail", "ebgail", "ebgail-paper", "gail-logit"]
        );
        for n in LearnerName::ALL {
            let name = n.as_str();
            assert_eq!(n.to_possible_value().unwrap().get_name(), name);
            assert_eq!(serde_json::to_string(&n).unwrap(), format!("\"{name}\""));
            assert_eq!(
                serde_json::from_str::<LearnerName>(&format!("\"{name}\"")).unwrap(),
                n
            );
            assert_eq!(n.to_string(), name);
            assert_eq!(name.parse::<LearnerName>().unwrap(), n);
        }
        // Tables print names in columns.
        assert_eq!(format!("{:<8}|", LearnerName::Gcl), "gcl     |");
    }

    #[test]
    fn learners_sort_in_the_order_results_are_shown() {
        let mut sorted = LearnerName::ALL;
        sorted.reverse();
        sorted.sort();
        assert_eq!(sorted, LearnerName::ALL);
        assert!(LearnerName::DEFAULT.is_sorted());
        assert_eq!(
            joined(&LearnerName::DEFAULT, ","),
            "bc,gcl,gail,ebgail",
            "the paper's four"
        );
    }

    #[test]
    fn an_unknown_name_is_refused_listing_the_valid_ones() {
        let from_text = "dagger".parse::<LearnerName>().unwrap_err().to_string();
        assert_eq!(
            from_text,
            "unknown learner `dagger`; valid learners: bc, gcl, gail, ebgail, ebgail-paper, gail-logit"
        );
        // In a file: serde's message names the value and every valid one.
        let from_file = serde_json::from_str::<LearnerName>("\"EB-GAIL\"")
            .unwrap_err()
            .to_string();
        assert!(
            from_file.contains("`EB-GAIL`") && from_file.contains("`ebgail-paper`"),
            "{from_file}"
        );
    }

    #[test]
    fn each_learner_has_its_own_colour_and_a_display_name() {
        for (k, a) in LearnerName::ALL.iter().enumerate() {
            for b in &LearnerName::ALL[..k] {
                assert_ne!(a.color(), b.color(), "{a} and {b}");
                assert_ne!(a.display_name(), b.display_name(), "{a} and {b}");
            }
        }
        assert_eq!(LearnerName::Ebgail.display_name(), "EB-GAIL");
        assert!(!LearnerName::Bc.takes_env_steps() && LearnerName::Gail.takes_env_steps());
    }
}
