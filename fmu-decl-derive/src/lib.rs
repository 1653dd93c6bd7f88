//! `#[derive(Declared)]` for `fmu-decl`: reads one `#[var(...)]` attribute per variable on the
//! fields of a struct and generates the variable table, typed get/set by index, `Default` from
//! the start values, and a `<Struct>Names` struct of the variables' names.
//!
//! Keys of `#[var(...)]`:
//! - `parameter` (the default), `input`, `output`, `local`: the causality;
//! - `derivative = "x"`: a local that is the time derivative of the continuous state `x`;
//! - `name = "I"`: the variable's name (default: the field's name);
//! - `unit = "m"`, `min = EXPR`, `max = EXPR`, `start = EXPR`;
//! - `description = "..."` (default: the field's doc comment);
//! - `depends = ["x", "y"]`: an output's direct dependencies on inputs;
//! - `variability = "tunable"` (default: fixed for parameters, continuous for Real inputs and
//!   outputs, discrete otherwise);
//! - `flatten`: the field is a nested `Declared` block whose variables follow in order;
//!   with `tunable = ["m", "I"]` the named parameters of the block are tunable here (a block
//!   shared by several models keeps its own variability elsewhere);
//! - `skip`: the field is no variable (it takes `Default::default()`).
//!
//! An array field `[T; N]` carries N attributes, one per element, in order, or one attribute
//! with the key `each`: it declares every element, its `name`, `description` and `derivative`
//! with `{}` standing for the element's 1-based index (`name = "theta[{}]"`); such an array
//! needs a literal length.

use proc_macro::TokenStream;
use proc_macro2::{Span, TokenStream as Tokens};
use quote::{format_ident, quote};
use syn::{Data, DeriveInput, Expr, Fields, LitStr, Type, parse_macro_input};

mod spec;
use spec::{Spec, parse_spec};

#[proc_macro_derive(Declared, attributes(var))]
pub fn derive_declared(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    match expand(&input) {
        Ok(t) => t.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

/// The field's doc comment, lines joined by spaces.
fn doc_of(attrs: &[syn::Attribute]) -> Option<String> {
    let lines: Vec<String> = attrs
        .iter()
        .filter(|a| a.path().is_ident("doc"))
        .filter_map(|a| match &a.meta {
            syn::Meta::NameValue(nv) => match &nv.value {
                Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => Some(s.value().trim().to_string()),
                _ => None,
            },
            _ => None,
        })
        .filter(|l| !l.is_empty())
        .collect();
    (!lines.is_empty()).then(|| lines.join(" "))
}

fn is_string(ty: &Type) -> bool {
    matches!(ty, Type::Path(p) if p.path.is_ident("String"))
}

fn opt_str(l: &Option<LitStr>) -> Tokens {
    match l {
        Some(l) => quote!(::core::option::Option::Some(#l)),
        None => quote!(::core::option::Option::None),
    }
}

fn opt_f64(e: &Option<Expr>) -> Tokens {
    match e {
        Some(e) => quote!(::core::option::Option::Some((#e) as f64)),
        None => quote!(::core::option::Option::None),
    }
}

/// One row of the table for an element of type `ty` declared by `s`.
fn row(
    s: &Spec,
    default_name: &str,
    doc: &Option<String>,
    ty: &Type,
    span: Span,
) -> syn::Result<Tokens> {
    let name = s
        .name
        .clone()
        .unwrap_or_else(|| LitStr::new(default_name, span));
    let description = match (&s.description, doc) {
        (Some(d), _) => d.clone(),
        (None, Some(d)) => LitStr::new(d, span),
        (None, None) => {
            return Err(syn::Error::new(
                span,
                format!(
                    "variable `{}` needs a description (description = \"...\" or a doc comment)",
                    name.value()
                ),
            ));
        }
    };
    let causality = format_ident!("{}", s.causality.unwrap_or("Parameter"));
    let variability = match &s.variability {
        None => quote!(::fmu_decl::default_variability(
            ::fmu_decl::Causality::#causality,
            <#ty as ::fmu_decl::Field>::KIND
        )),
        Some(v) => {
            let id = match v.value().as_str() {
                "fixed" => "Fixed",
                "tunable" => "Tunable",
                "discrete" => "Discrete",
                "continuous" => "Continuous",
                _ => return Err(syn::Error::new_spanned(v, "unknown variability")),
            };
            let id = format_ident!("{id}");
            quote!(::fmu_decl::Variability::#id)
        }
    };
    let unit = opt_str(&s.unit);
    let (min, max) = (opt_f64(&s.min), opt_f64(&s.max));
    let deps = &s.depends;
    let derivative = opt_str(&s.derivative);
    Ok(quote! {
        out.push(::fmu_decl::Variable {
            name: #name,
            kind: <#ty as ::fmu_decl::Field>::KIND,
            causality: ::fmu_decl::Causality::#causality,
            variability: #variability,
            unit: #unit,
            min: #min,
            max: #max,
            description: #description,
            depends_on: &[#(#deps),*],
            start: ::core::option::Option::None,
            derivative_of: #derivative,
        });
    })
}

fn start_of(s: &Spec, ty: &Type) -> Tokens {
    match &s.start {
        Some(e) if is_string(ty) => quote!(::std::string::String::from(#e)),
        Some(e) => quote!(#e),
        None => quote!(::core::default::Default::default()),
    }
}

/// The specs of the `n` elements of an array declared by one `each` spec: `{}` in its name,
/// description and derivative becomes the element's 1-based index.
fn expand_each(s: &Spec, n: usize, span: Span) -> syn::Result<Vec<Spec>> {
    let Some(name) = &s.name else {
        return Err(syn::Error::new(span, "`each` needs a name with `{}`"));
    };
    if !name.value().contains("{}") {
        return Err(syn::Error::new_spanned(
            name,
            "`each` needs `{}` in the name",
        ));
    }
    let at = |l: &Option<LitStr>, j: usize| {
        l.as_ref()
            .map(|l| LitStr::new(&l.value().replace("{}", &(j + 1).to_string()), l.span()))
    };
    Ok((0..n)
        .map(|j| Spec {
            name: at(&s.name, j),
            description: at(&s.description, j),
            derivative: at(&s.derivative, j),
            each: false,
            ..s.clone()
        })
        .collect())
}

fn array_len(ty: &syn::TypeArray) -> syn::Result<usize> {
    match &ty.len {
        Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(n),
            ..
        }) => n.base10_parse(),
        other => Err(syn::Error::new_spanned(
            other,
            "an array variable needs a literal length",
        )),
    }
}

fn expand(input: &DeriveInput) -> syn::Result<Tokens> {
    let ident = &input.ident;
    let vis = &input.vis;
    let Data::Struct(data) = &input.data else {
        return Err(syn::Error::new_spanned(ident, "Declared is for structs"));
    };
    let Fields::Named(fields) = &data.fields else {
        return Err(syn::Error::new_spanned(
            ident,
            "Declared needs named fields",
        ));
    };
    let names_ident = format_ident!("{ident}Names");

    let mut widths: Vec<Tokens> = Vec::new();
    let mut rows = Vec::new();
    let mut get_arms = Vec::new();
    let mut set_arms = Vec::new();
    let mut reals_arms = Vec::new();
    let mut reals_mut_arms = Vec::new();
    let mut defaults = Vec::new();
    let mut names_fields = Vec::new();
    let mut names_values = Vec::new();
    let mut asserts = Vec::new();

    for field in &fields.named {
        let f = field.ident.as_ref().unwrap();
        let span = f.span();
        let fname = f.to_string().trim_start_matches("r#").to_string();
        let doc = doc_of(&field.attrs);
        let specs = field
            .attrs
            .iter()
            .filter(|a| a.path().is_ident("var"))
            .map(parse_spec)
            .collect::<syn::Result<Vec<_>>>()?;
        let ty = &field.ty;
        if specs.is_empty() {
            return Err(syn::Error::new(
                span,
                format!("field `{fname}` needs #[var(...)] (or #[var(skip)])"),
            ));
        }
        if specs.iter().any(|s| s.skip) {
            defaults.push(quote!(#f: ::core::default::Default::default()));
            continue;
        }
        let k = widths.len();
        let lo = format_ident!("__F{k}");
        let hi = format_ident!("__F{}", k + 1);
        if specs.iter().any(|s| s.flatten) {
            if specs.len() != 1 {
                return Err(syn::Error::new(
                    span,
                    "a flattened field takes one #[var(flatten)]",
                ));
            }
            widths.push(quote!(<#ty as ::fmu_decl::Declared>::LEN));
            let tunable = &specs[0].tunable;
            rows.push(quote!({
                let from = out.len();
                <#ty as ::fmu_decl::Declared>::rows(out);
                ::fmu_decl::make_tunable(&mut out[from..], &[#(#tunable),*]);
            }));
            get_arms.push(quote!(i @ #lo..#hi => ::fmu_decl::Declared::get(&self.#f, i - #lo),));
            set_arms.push(
                quote!(i @ #lo..#hi => ::fmu_decl::Declared::set(&mut self.#f, i - #lo, value),),
            );
            reals_arms
                .push(quote!(i @ #lo..#hi => ::fmu_decl::Declared::reals(&self.#f, i - #lo),));
            reals_mut_arms.push(
                quote!(i @ #lo..#hi => ::fmu_decl::Declared::reals_mut(&mut self.#f, i - #lo),),
            );
            defaults.push(quote!(#f: ::core::default::Default::default()));
            names_fields.push(quote!(pub #f: <#ty as ::fmu_decl::Declared>::Names));
            names_values.push(quote!(#f: <#ty as ::fmu_decl::Declared>::NAMES));
        } else if let Type::Array(arr) = ty {
            let specs = match specs.as_slice() {
                [s] if s.each => expand_each(s, array_len(arr)?, span)?,
                _ if specs.iter().any(|s| s.each) => {
                    return Err(syn::Error::new(
                        span,
                        format!("`each` declares every element of `{fname}` in one attribute"),
                    ));
                }
                _ => specs,
            };
            let n = specs.len();
            let len_expr = &arr.len;
            asserts.push(quote!(const _: () = ::core::assert!((#len_expr) == #n, "an array variable needs one #[var(...)] per element");));
            if array_len(arr).is_ok_and(|len| len != n) {
                return Err(syn::Error::new(
                    span,
                    format!(
                        "array field `{fname}` needs one #[var(...)] attribute per element (it has {n})"
                    ),
                ));
            }
            let elem = &*arr.elem;
            let mut element_names = Vec::new();
            let mut starts = Vec::new();
            for (j, s) in specs.iter().enumerate() {
                if s.name.is_none() {
                    return Err(syn::Error::new(
                        span,
                        format!("element {j} of `{fname}` needs a name"),
                    ));
                }
                rows.push(row(s, &fname, &doc, elem, span)?);
                element_names.push(s.name.clone().unwrap());
                starts.push(start_of(s, elem));
            }
            widths.push(quote!(#n));
            get_arms.push(quote!(i @ #lo..#hi => ::core::option::Option::Some(::fmu_decl::Field::get(&self.#f[i - #lo])),));
            set_arms.push(
                quote!(i @ #lo..#hi => ::fmu_decl::Field::set(&mut self.#f[i - #lo], value),),
            );
            reals_arms
                .push(quote!(i @ #lo..#hi => ::fmu_decl::Field::as_reals(&self.#f[i - #lo..]),));
            reals_mut_arms.push(
                quote!(i @ #lo..#hi => ::fmu_decl::Field::as_reals_mut(&mut self.#f[i - #lo..]),),
            );
            defaults.push(quote!(#f: [#(#starts),*]));
            names_fields.push(quote!(pub #f: [&'static str; #n]));
            names_values.push(quote!(#f: [#(#element_names),*]));
        } else {
            if specs.len() != 1 {
                return Err(syn::Error::new(
                    span,
                    "a scalar field takes one #[var(...)]",
                ));
            }
            let s = &specs[0];
            rows.push(row(s, &fname, &doc, ty, span)?);
            widths.push(quote!(1usize));
            get_arms.push(
                quote!(#lo => ::core::option::Option::Some(::fmu_decl::Field::get(&self.#f)),),
            );
            set_arms.push(quote!(#lo => ::fmu_decl::Field::set(&mut self.#f, value),));
            reals_arms.push(
                quote!(#lo => ::fmu_decl::Field::as_reals(::core::slice::from_ref(&self.#f)),),
            );
            reals_mut_arms.push(
                quote!(#lo => ::fmu_decl::Field::as_reals_mut(::core::slice::from_mut(&mut self.#f)),),
            );
            defaults.push({
                let st = start_of(s, ty);
                quote!(#f: #st)
            });
            let name = s.name.clone().unwrap_or_else(|| LitStr::new(&fname, span));
            names_fields.push(quote!(pub #f: &'static str));
            names_values.push(quote!(#f: #name));
        }
    }

    // Offsets: __F0 = 0, __F{k+1} = __F{k} + width_k.
    let mut consts = vec![quote!(
        #[allow(dead_code, non_upper_case_globals)]
        const __F0: usize = 0;
    )];
    for (k, w) in widths.iter().enumerate() {
        let a = format_ident!("__F{k}");
        let b = format_ident!("__F{}", k + 1);
        consts.push(quote!(#[allow(dead_code, non_upper_case_globals)] const #b: usize = #a + #w;));
    }
    let len = if widths.is_empty() {
        quote!(0usize)
    } else {
        quote!(#(#widths)+*)
    };
    let names_doc = LitStr::new(
        &format!("The variable names of [`{ident}`], shaped like it (`{ident}::NAMES`)."),
        Span::call_site(),
    );
    let (impl_generics, ty_generics, where_clause) = input.generics.split_for_impl();
    Ok(quote! {
        #(#asserts)*

        #[doc = #names_doc]
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #vis struct #names_ident {
            #(#names_fields,)*
        }

        impl #impl_generics ::core::default::Default for #ident #ty_generics #where_clause {
            /// The start values of the declaration.
            fn default() -> Self {
                Self { #(#defaults,)* }
            }
        }

        impl #impl_generics ::fmu_decl::Declared for #ident #ty_generics #where_clause {
            const LEN: usize = #len;
            type Names = #names_ident;
            const NAMES: #names_ident = #names_ident { #(#names_values,)* };

            fn rows(out: &mut ::std::vec::Vec<::fmu_decl::Variable>) {
                #(#rows)*
            }

            #[inline]
            fn get(&self, index: usize) -> ::core::option::Option<::fmu_decl::Value<'_>> {
                #(#consts)*
                #[allow(unreachable_patterns)]
                match index {
                    #(#get_arms)*
                    _ => ::core::option::Option::None,
                }
            }

            #[inline]
            fn set(&mut self, index: usize, value: ::fmu_decl::Value<'_>) -> ::core::result::Result<(), ::std::string::String> {
                #(#consts)*
                #[allow(unreachable_patterns)]
                match index {
                    #(#set_arms)*
                    _ => ::core::result::Result::Err(::std::format!("no variable with index {index}")),
                }
            }

            #[inline]
            fn reals(&self, index: usize) -> ::core::option::Option<&[f64]> {
                #(#consts)*
                #[allow(unreachable_patterns)]
                match index {
                    #(#reals_arms)*
                    _ => ::core::option::Option::None,
                }
            }

            #[inline]
            fn reals_mut(&mut self, index: usize) -> ::core::option::Option<&mut [f64]> {
                #(#consts)*
                #[allow(unreachable_patterns)]
                match index {
                    #(#reals_mut_arms)*
                    _ => ::core::option::Option::None,
                }
            }

            fn table() -> &'static [::fmu_decl::Variable] {
                static TABLE: ::std::sync::OnceLock<::std::vec::Vec<::fmu_decl::Variable>> =
                    ::std::sync::OnceLock::new();
                TABLE.get_or_init(::fmu_decl::build_table::<Self>)
            }
        }
    })
}
