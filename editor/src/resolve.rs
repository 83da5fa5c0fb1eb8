//! How the `rpar` commands name providers: every provider comes from the
//! registry by id, with `--option [KIND:]KEY=VALUE` configuration.
//!
//! A robot argument is a provider id (`robot/scorbot-er7`), the name of a
//! registered robot (`scorbot-er7`), or a description file or folder
//! (`robot.ron`, `.urdf`, a robot folder), which goes to the first robot
//! provider that reads the option `path` (the data-robot loader).

use rpar_sdk::registry::{Kind, OptimizerKind, RobotKind};
use rpar_sdk::{Optimizer, ProviderConfig, ProviderId, ProviderKind, Registry, RobotModel};

/// The options of `--option [KIND:]KEY=VALUE` for `kind`: entries prefixed
/// with the kind (`robot:path=…`), and unprefixed ones when `kind` is the
/// command's `primary` kind.
pub fn options_for(options: &[String], kind: ProviderKind, primary: ProviderKind) -> Result<ProviderConfig, String> {
    let mut cfg = ProviderConfig::default();
    for o in options {
        let (prefix, kv) = match o.split_once(':') {
            Some((p, kv)) if ProviderKind::from_prefix(p).is_some() => (ProviderKind::from_prefix(p), kv),
            _ => (None, o.as_str()),
        };
        if prefix.unwrap_or(primary) != kind {
            continue;
        }
        let (k, v) = kv.split_once('=').ok_or_else(|| format!("--option {o:?}: expected [KIND:]KEY=VALUE"))?;
        cfg = cfg.with(k, v);
    }
    Ok(cfg)
}

/// The id `spec` names among the registered providers of `K`: the id
/// itself, or `kind/spec` for a bare name. `None` when neither is registered.
pub fn registered_id<K: Kind>(registry: &Registry, spec: &str) -> Option<ProviderId> {
    let full = if spec.contains('/') { spec.to_owned() } else { format!("{}/{spec}", K::KIND.prefix()) };
    ProviderId::parse(&full).ok().filter(|id| id.kind() == K::KIND && registry.info(id.as_str()).is_some())
}

/// The robot `spec` names (see the module docs), created with `config`.
pub fn robot(registry: &Registry, spec: &str, config: ProviderConfig) -> Result<Box<dyn RobotModel>, String> {
    if let Some(id) = registered_id::<RobotKind>(registry, spec) {
        return registry.create::<RobotKind>(id.as_str(), &config).map_err(|e| e.to_string());
    }
    // `robot/…` is an id, not a file name: say that it is not registered.
    if ProviderId::parse(spec).is_ok_and(|id| id.kind() == ProviderKind::Robot) {
        return registry.create::<RobotKind>(spec, &config).map_err(|e| e.to_string());
    }
    let loader = registry.providers(ProviderKind::Robot).find(|i| i.reads_option("path")).map(|i| i.id.to_string());
    match loader {
        Some(id) => registry.create::<RobotKind>(&id, &config.with("path", spec)).map_err(|e| e.to_string()),
        None => {
            let known: Vec<&str> = registry.providers(ProviderKind::Robot).map(|i| i.id.as_str()).collect();
            Err(format!("no robot {spec:?}: not a registered robot ({}) and no robot provider loads description files", known.join(", ")))
        }
    }
}

/// The optimiser `spec` names (an id or a bare name), or the registry's
/// default optimiser when `spec` is `None`; with its id.
pub fn optimizer(registry: &Registry, spec: Option<&str>, config: &ProviderConfig) -> Result<(ProviderId, Box<dyn Optimizer>), String> {
    let id = match spec {
        Some(s) => registered_id::<OptimizerKind>(registry, s).ok_or_else(|| {
            let known: Vec<&str> = registry.providers(ProviderKind::Optimizer).map(|i| i.id.as_str()).collect();
            format!("unknown optimizer {s:?} (known: {})", known.join(", "))
        })?,
        None => registry.default_id(ProviderKind::Optimizer).cloned().ok_or("no optimizer is registered")?,
    };
    let opt = registry.create::<OptimizerKind>(id.as_str(), config).map_err(|e| e.to_string())?;
    Ok((id, opt))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_go_to_their_kind() {
        let opts = ["path=a.urdf".to_owned(), "optimizer:tol=1".to_owned(), "robot:x=2".to_owned()];
        let robot = options_for(&opts, ProviderKind::Robot, ProviderKind::Robot).expect("valid");
        assert_eq!((robot.get("path"), robot.get("x"), robot.get("tol")), (Some("a.urdf"), Some("2"), None));
        let opt = options_for(&opts, ProviderKind::Optimizer, ProviderKind::Robot).expect("valid");
        assert_eq!((opt.get("tol"), opt.get("path")), (Some("1"), None));
        assert!(options_for(&["nokey".to_owned()], ProviderKind::Robot, ProviderKind::Robot).unwrap_err().contains("KEY=VALUE"));
    }
}
