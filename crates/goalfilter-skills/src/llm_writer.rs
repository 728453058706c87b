//! The LLM skill writer: the primitive API text, three example skills, the goal, the scene, the
//! human's demonstration and (when refining) the previous script go to an OpenAI-compatible
//! server through the same [`ChatClient`] as the transition model. Each answer's code is
//! compiled and dry-run in the sandbox against the episode's starting scene; the first that
//! yields a plan is returned, and when none does the writer fails with every reason (the caller,
//! [`crate::learn`], keeps the previous version and logs the failure).

use std::fmt::Write as _;
use std::time::Instant;

use goalfilter_llm::chat::snippet;
use goalfilter_llm::{ChatClient, LlmConfig};
use serde_json::Value;

use crate::{
    API_REFERENCE, Budget, Provenance, SkillError, SkillRunner, SkillScene, SkillWriter,
    WriteRequest, WrittenSkill,
};

/// Writes skills with a language model.
#[derive(Debug)]
pub struct LlmSkillWriter {
    client: ChatClient,
    runner: SkillRunner,
    /// Why answers were refused, most recent last (for reports).
    pub refused: Vec<String>,
}

const EXAMPLES: &[(&str, &str)] = &[
    (
        "open(oven)",
        include_str!("../../../skills/open_hinged.luau"),
    ),
    ("pick(bread)", include_str!("../../../skills/pick.luau")),
    (
        "place(bread, oven)",
        include_str!("../../../skills/place.luau"),
    ),
];

/// The system message: the task, the API and the examples.
pub fn skill_system_message() -> String {
    let mut s = String::from(
        "You write skills for a robot arm that helps a person who teleoperates it. A skill is a \
         short Luau script that builds the plan for one goal ACTION(OBJECT) or \
         ACTION(OBJECT, TARGET). Write waypoints in the frame of the goal's object (or target) so \
         the skill still works when the object has moved. Answer with one ```lua code block and \
         nothing else.\n\nThe API:\n\n",
    );
    s.push_str(API_REFERENCE);
    s.push_str("\n\nExamples:\n");
    for (goal, source) in EXAMPLES {
        let _ = write!(
            s,
            "\nA skill for {goal}:\n```lua\n{}\n```\n",
            source.trim_end()
        );
    }
    s
}

/// The user message for one request.
pub fn skill_user_message(request: &WriteRequest<'_>) -> String {
    let mut s = format!(
        "Goal: {}\n\nObjects (as object(id) returns them):\n",
        request.goal
    );
    objects_text(&mut s, request.scene);
    let demo = request.demonstration;
    let _ = writeln!(
        s,
        "\nThe person's own demonstration of the goal, as waypoints in the frame of {:?} as it \
         stood when they began (metres):",
        demo.anchor
    );
    for (i, w) in demo.waypoints.iter().enumerate() {
        let [x, y, z] = w.position_m;
        let _ = write!(s, "  {i}. ({x:.3}, {y:.3}, {z:.3})");
        if let Some(g) = w.gripper {
            let _ = write!(
                s,
                " gripper {}",
                if g == goalfilter_core::Gripper::Closed {
                    "closed"
                } else {
                    "open"
                }
            );
        }
        if w.anchor_moving {
            s.push_str(" (the object was moving)");
        }
        s.push('\n');
    }
    if let Some(previous) = request.previous.map(|p| p.source) {
        let _ = write!(
            s,
            "\nThe skill the robot used, which the person corrected:\n```lua\n{}\n```\n\
             Keep what the person did not change and follow them where they did.\n",
            previous.trim_end()
        );
    }
    let _ = write!(s, "\nWrite the skill for {}.", request.goal);
    s
}

fn objects_text(s: &mut String, scene: &SkillScene) {
    for o in &scene.objects {
        let p = o.world_from_object.position_m;
        let heading = o.world_from_object.orientation * nalgebra::Vector3::x();
        let _ = write!(
            s,
            "  {}: position ({:.3}, {:.3}, {:.3}), yaw {:.2}, size ({:.3}, {:.3}, {:.3})",
            o.id,
            p.x,
            p.y,
            p.z,
            heading.y.atan2(heading.x),
            o.size_m.x,
            o.size_m.y,
            o.size_m.z
        );
        if let Some(j) = &o.joint {
            let _ = write!(
                s,
                ", {:?} joint axis ({:.2}, {:.2}, {:.2}) value {:.3} of {:.3}..{:.3}, handle at ({:.3}, {:.3}, {:.3})",
                j.kind,
                j.axis.x,
                j.axis.y,
                j.axis.z,
                j.value,
                j.lower,
                j.upper,
                j.handle_m.x,
                j.handle_m.y,
                j.handle_m.z
            );
        }
        s.push('\n');
    }
}

/// The script in an answer: the first fenced code block (```lua, ```luau or bare), else the
/// whole answer when it has no fence at all; `None` when there is nothing.
pub fn extract_script(answer: &str) -> Option<String> {
    if let Some(start) = answer.find("```") {
        let after = &answer[start + 3..];
        let body_start = after.find('\n').map_or(after.len(), |i| i + 1);
        let body = &after[body_start..];
        let end = body.find("```").unwrap_or(body.len());
        let code = body[..end].trim();
        return (!code.is_empty()).then(|| format!("{code}\n"));
    }
    let code = answer.trim();
    (!code.is_empty()).then(|| format!("{code}\n"))
}

impl LlmSkillWriter {
    /// Settings for writing code rather than goals: up to 1024 tokens, temperature 0.2, two
    /// answers per request; the server is the default local one.
    pub fn default_config() -> LlmConfig {
        LlmConfig {
            max_tokens: 1024,
            temperature: 0.2,
            samples_per_request: 2,
            ..LlmConfig::default()
        }
    }

    /// A writer for the server in `config`.
    ///
    /// # Errors
    /// [`SkillError::Setup`] for a bad configuration or a sandbox that cannot be made.
    pub fn new(config: LlmConfig) -> Result<Self, SkillError> {
        Ok(Self {
            client: ChatClient::new(config).map_err(|e| SkillError::Setup(e.to_string()))?,
            runner: SkillRunner::new(Budget::default())?,
            refused: Vec::new(),
        })
    }

    /// HTTP requests made so far.
    pub fn calls(&self) -> usize {
        self.client.calls()
    }
}

impl SkillWriter for LlmSkillWriter {
    fn name(&self) -> &'static str {
        "llm"
    }

    fn write(&mut self, request: &WriteRequest<'_>) -> Result<WrittenSkill, SkillError> {
        let fail = |message: String| SkillError::Writer {
            writer: "llm",
            goal: request.goal.to_string(),
            message,
        };
        let config = &self.client.config;
        let deadline = Instant::now() + config.deadline;
        let choices = self
            .client
            .complete(
                &skill_system_message(),
                &skill_user_message(request),
                None,
                config.samples_per_request,
                0x5EED,
                deadline,
            )
            .map_err(|e| fail(e.to_string()))?;
        let label = request.goal.to_string();
        let mut reasons = Vec::new();
        for (i, choice) in choices.iter().enumerate() {
            let content = choice
                .pointer("/message/content")
                .and_then(Value::as_str)
                .unwrap_or_default();
            let Some(source) = extract_script(content) else {
                reasons.push(format!("answer {i}: no code in it"));
                continue;
            };
            match self
                .runner
                .plan(&label, &source, request.goal, request.scene)
            {
                Ok(_) => {
                    return Ok(WrittenSkill {
                        source,
                        provenance: Provenance::Llm,
                        note: format!(
                            "written by {} (answer {i}){}",
                            config.model,
                            if request.previous.is_some() {
                                ", correcting the previous version"
                            } else {
                                ""
                            }
                        ),
                    });
                }
                Err(e) => reasons.push(format!("answer {i}: {e} [{}]", snippet(&source))),
            }
        }
        self.refused.extend(reasons.iter().cloned());
        Err(fail(format!(
            "no answer passed the dry run: {}",
            if reasons.is_empty() {
                "the server sent no answers".to_owned()
            } else {
                reasons.join("; ")
            }
        )))
    }
}
