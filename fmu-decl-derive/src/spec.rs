//! One `#[var(...)]` attribute read into a [`Spec`]: the keys the crate's documentation lists.

use syn::{Expr, LitStr};

#[derive(Default, Clone)]
pub(crate) struct Spec {
    pub(crate) causality: Option<&'static str>,
    pub(crate) name: Option<LitStr>,
    pub(crate) unit: Option<LitStr>,
    pub(crate) min: Option<Expr>,
    pub(crate) max: Option<Expr>,
    pub(crate) start: Option<Expr>,
    pub(crate) description: Option<LitStr>,
    pub(crate) depends: Vec<LitStr>,
    pub(crate) tunable: Vec<LitStr>,
    pub(crate) derivative: Option<LitStr>,
    pub(crate) variability: Option<LitStr>,
    pub(crate) flatten: bool,
    pub(crate) skip: bool,
    pub(crate) each: bool,
}

pub(crate) fn parse_spec(attr: &syn::Attribute) -> syn::Result<Spec> {
    let mut s = Spec::default();
    attr.parse_nested_meta(|meta| {
        let key = meta
            .path
            .get_ident()
            .map(|i| i.to_string())
            .unwrap_or_default();
        match key.as_str() {
            "parameter" | "input" | "output" | "local" => {
                if s.causality.is_some() {
                    return Err(meta.error("causality given twice"));
                }
                s.causality = Some(match key.as_str() {
                    "parameter" => "Parameter",
                    "input" => "Input",
                    "local" => "Local",
                    _ => "Output",
                });
            }
            "flatten" => s.flatten = true,
            "skip" => s.skip = true,
            "each" => s.each = true,
            "name" => s.name = Some(meta.value()?.parse()?),
            "unit" => s.unit = Some(meta.value()?.parse()?),
            "description" => s.description = Some(meta.value()?.parse()?),
            "variability" => s.variability = Some(meta.value()?.parse()?),
            "derivative" => s.derivative = Some(meta.value()?.parse()?),
            "min" => s.min = Some(meta.value()?.parse()?),
            "max" => s.max = Some(meta.value()?.parse()?),
            "start" => s.start = Some(meta.value()?.parse()?),
            "depends" | "tunable" => {
                let list: syn::ExprArray = meta.value()?.parse()?;
                for e in list.elems {
                    match e {
                        Expr::Lit(syn::ExprLit {
                            lit: syn::Lit::Str(l),
                            ..
                        }) if key == "depends" => s.depends.push(l),
                        Expr::Lit(syn::ExprLit {
                            lit: syn::Lit::Str(l),
                            ..
                        }) => s.tunable.push(l),
                        other => {
                            return Err(syn::Error::new_spanned(
                                other,
                                format!("{key} takes string literals"),
                            ));
                        }
                    }
                }
            }
            _ => return Err(meta.error(format!("unknown key `{key}` in #[var(...)]"))),
        }
        Ok(())
    })?;
    Ok(s)
}
