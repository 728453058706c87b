//! The sandbox every skill script runs in, with its budgets.

use std::cell::RefCell;
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use mlua::{Lua, LuaOptions, StdLib, VmState};

use crate::error::SkillError;

/// What one run of a script may use. Defaults: ample for a plan of a few hundred waypoints,
/// small enough that a runaway script is stopped long before anyone notices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Interrupt checks (Luau checks at calls and loop back-edges). Default 200 000.
    pub operations: u64,
    /// Wall-clock time. Default 50 ms.
    pub time: Duration,
    /// Heap the script may hold. Default 16 MiB.
    pub memory_bytes: usize,
}

impl Default for Budget {
    fn default() -> Self {
        Self {
            operations: 200_000,
            time: Duration::from_millis(50),
            memory_bytes: 16 << 20,
        }
    }
}

/// Globals a script must not see, removed before the sandbox is sealed.
const REMOVED_GLOBALS: &[&str] = &[
    "require",
    "loadstring",
    "load",
    "dofile",
    "loadfile",
    "getfenv",
    "setfenv",
    "debug",
    "os",
    "io",
    "print",
    "collectgarbage",
    "gcinfo",
    "newproxy",
];

const NOT_EXCEEDED: u8 = 0;
const OPERATIONS_EXCEEDED: u8 = 1;
const TIME_EXCEEDED: u8 = 2;

#[derive(Debug)]
struct Meter {
    operations: AtomicU64,
    deadline_ns: AtomicU64,
    exceeded: AtomicU8,
}

/// A script's source and its bytecode.
type Compiled = (Box<str>, Rc<[u8]>);

/// A Luau state with the outside world removed and budgets on every run.
pub struct Sandbox {
    lua: Lua,
    budget: Budget,
    meter: Arc<Meter>,
    epoch: Instant,
    compiled: RefCell<HashMap<u64, Compiled>>,
}

impl std::fmt::Debug for Sandbox {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sandbox")
            .field("budget", &self.budget)
            .finish_non_exhaustive()
    }
}

fn setup(e: &mlua::Error) -> SkillError {
    SkillError::Setup(e.to_string())
}

impl Sandbox {
    /// A fresh sandbox: math, table, string, utf8 and bit32 only; no os, io, debug or loaders.
    ///
    /// # Errors
    /// [`SkillError::Setup`] if Luau refuses the set-up (it should not).
    pub fn new(budget: Budget) -> Result<Self, SkillError> {
        Self::with_api(budget, |_| Ok(()))
    }

    /// A fresh sandbox with extra globals registered by `register` before the library is sealed.
    ///
    /// # Errors
    /// [`SkillError::Setup`] if Luau refuses the set-up or `register` fails.
    pub fn with_api(
        budget: Budget,
        register: impl FnOnce(&Lua) -> mlua::Result<()>,
    ) -> Result<Self, SkillError> {
        let libs = StdLib::MATH | StdLib::TABLE | StdLib::STRING | StdLib::UTF8 | StdLib::BIT;
        let lua = Lua::new_with(libs, LuaOptions::default()).map_err(|e| setup(&e))?;
        let globals = lua.globals();
        for name in REMOVED_GLOBALS {
            globals
                .raw_set(*name, mlua::Value::Nil)
                .map_err(|e| setup(&e))?;
        }
        register(&lua).map_err(|e| setup(&e))?;
        lua.sandbox(true).map_err(|e| setup(&e))?;
        let meter = Arc::new(Meter {
            operations: AtomicU64::new(0),
            deadline_ns: AtomicU64::new(u64::MAX),
            exceeded: AtomicU8::new(NOT_EXCEEDED),
        });
        let epoch = Instant::now();
        let (interrupt_meter, max_operations) = (Arc::clone(&meter), budget.operations);
        lua.set_interrupt(move |_| {
            let m = &interrupt_meter;
            if m.operations.fetch_add(1, Ordering::Relaxed) >= max_operations {
                m.exceeded.store(OPERATIONS_EXCEEDED, Ordering::Relaxed);
                return Err(mlua::Error::runtime("operation budget exceeded"));
            }
            let now_ns = u64::try_from(epoch.elapsed().as_nanos()).unwrap_or(u64::MAX);
            if now_ns > m.deadline_ns.load(Ordering::Relaxed) {
                m.exceeded.store(TIME_EXCEEDED, Ordering::Relaxed);
                return Err(mlua::Error::runtime("time budget exceeded"));
            }
            Ok(VmState::Continue)
        });
        lua.set_memory_limit(budget.memory_bytes)
            .map_err(|e| setup(&e))?;
        Ok(Self {
            lua,
            budget,
            meter,
            epoch,
            compiled: RefCell::new(HashMap::new()),
        })
    }

    /// The Luau state, to register the primitive API.
    pub fn lua(&self) -> &Lua {
        &self.lua
    }

    /// Compiles and runs `source` (named `name` in errors) within the budget and returns what it
    /// returns, converted by `take`.
    ///
    /// # Errors
    /// [`SkillError::Compile`], [`SkillError::Runtime`] or the budget that was exceeded.
    pub fn run<T>(
        &self,
        name: &str,
        source: &str,
        take: impl FnOnce(&Lua, mlua::Value) -> mlua::Result<T>,
    ) -> Result<T, SkillError> {
        // A fresh environment per run, reading through to the (read-only) library: globals a script
        // sets die with its run.
        let env = self.fresh_environment().map_err(|e| setup(&e))?;
        let bytecode = self.bytecode(name, source)?;
        let function = self
            .lua
            .load(&bytecode[..])
            .set_name(format!("={name}"))
            .set_mode(mlua::chunk::ChunkMode::Binary)
            .set_environment(env)
            .into_function()
            .map_err(|e| SkillError::Compile {
                name: name.to_owned(),
                message: first_line(&e),
            })?;
        self.meter.operations.store(0, Ordering::Relaxed);
        self.meter.exceeded.store(NOT_EXCEEDED, Ordering::Relaxed);
        let deadline = self.epoch.elapsed() + self.budget.time;
        self.meter.deadline_ns.store(
            u64::try_from(deadline.as_nanos()).unwrap_or(u64::MAX),
            Ordering::Relaxed,
        );
        let result = function
            .call::<mlua::Value>(())
            .and_then(|v| take(&self.lua, v));
        self.meter.deadline_ns.store(u64::MAX, Ordering::Relaxed);
        result.map_err(|e| self.classify(name, &e))
    }

    /// Scripts compiled so far (each distinct source once).
    pub fn compiled_scripts(&self) -> usize {
        self.compiled.borrow().len()
    }

    /// The bytecode of `source`, compiled once and cached by content hash (the source is kept
    /// beside it, so a hash collision recompiles instead of running the wrong script). Only
    /// bytecode compiled here is ever loaded.
    fn bytecode(&self, name: &str, source: &str) -> Result<Rc<[u8]>, SkillError> {
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        source.hash(&mut hasher);
        let key = hasher.finish();
        if let Some((cached, code)) = self.compiled.borrow().get(&key)
            && **cached == *source
        {
            return Ok(Rc::clone(code));
        }
        let code: Rc<[u8]> = compile(name, source)?.into();
        self.compiled
            .borrow_mut()
            .insert(key, (source.into(), Rc::clone(&code)));
        Ok(code)
    }

    fn fresh_environment(&self) -> mlua::Result<mlua::Table> {
        let env = self.lua.create_table()?;
        let meta = self.lua.create_table()?;
        meta.raw_set("__index", self.lua.globals())?;
        env.set_metatable(Some(meta))?;
        Ok(env)
    }

    fn classify(&self, name: &str, error: &mlua::Error) -> SkillError {
        let name = name.to_owned();
        match self.meter.exceeded.load(Ordering::Relaxed) {
            OPERATIONS_EXCEEDED => SkillError::OperationBudget {
                name,
                budget: self.budget.operations,
            },
            TIME_EXCEEDED => SkillError::TimeBudget {
                name,
                budget: self.budget.time,
            },
            _ if is_memory(error) => SkillError::MemoryBudget {
                name,
                budget_bytes: self.budget.memory_bytes,
            },
            _ => SkillError::Runtime {
                name,
                message: first_line(error),
            },
        }
    }
}

fn is_memory(error: &mlua::Error) -> bool {
    match error {
        mlua::Error::MemoryError(_) => true,
        mlua::Error::CallbackError { cause, .. } => is_memory(cause),
        other => other.to_string().contains("not enough memory"),
    }
}

/// `source` compiled to Luau bytecode, as every run compiles it, without running anything.
///
/// # Errors
/// [`SkillError::Compile`] naming `name` with the compiler's first line.
pub fn compile(name: &str, source: &str) -> Result<Vec<u8>, SkillError> {
    mlua::chunk::Compiler::new()
        .compile(source)
        .map_err(|e| SkillError::Compile {
            name: name.to_owned(),
            message: first_line(&e),
        })
}

fn first_line(error: &mlua::Error) -> String {
    error
        .to_string()
        .lines()
        .next()
        .unwrap_or_default()
        .to_owned()
}
