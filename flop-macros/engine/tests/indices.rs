//! The named indices of a plant's states and inputs: `Name::STATE` and `Name::INPUT`,
//! their structs `NameStates` and `NameInputs`, in a plant's expansion and in the stub
//! after an error.

/// The expansion as Rust items, and the messages of its `compile_error!`s.
fn expand(src: &str) -> (syn::File, Vec<String>) {
    let out = flop_engine::expand(src.parse().expect("lexes"));
    let file: syn::File = syn::parse2(out).expect("the expansion is valid Rust");
    let errors = file
        .items
        .iter()
        .filter_map(|item| match item {
            syn::Item::Macro(m)
                if m.mac
                    .path
                    .segments
                    .last()
                    .is_some_and(|s| s.ident == "compile_error") =>
            {
                Some(
                    m.mac
                        .parse_body::<syn::LitStr>()
                        .expect("a message")
                        .value(),
                )
            }
            _ => None,
        })
        .collect();
    (file, errors)
}

/// The inherent `impl` of the plant `name` (not a trait's).
fn inherent<'a>(file: &'a syn::File, name: &str) -> &'a syn::ItemImpl {
    file.items
        .iter()
        .find_map(|item| match item {
            syn::Item::Impl(i)
                if i.trait_.is_none()
                    && matches!(&*i.self_ty, syn::Type::Path(p) if p.path.is_ident(name)) =>
            {
                Some(i)
            }
            _ => None,
        })
        .expect("the plant's inherent impl")
}

/// The associated constant `konst` of `imp`: its type's name and its fields' values, in
/// order.
fn index_const(imp: &syn::ItemImpl, konst: &str) -> (String, Vec<(String, usize)>) {
    let c = imp
        .items
        .iter()
        .find_map(|item| match item {
            syn::ImplItem::Const(c) if c.ident == konst => Some(c),
            _ => None,
        })
        .unwrap_or_else(|| panic!("`{konst}` in the inherent impl"));
    assert!(
        matches!(c.vis, syn::Visibility::Public(_)),
        "`{konst}` is pub"
    );
    let ty = quote::ToTokens::to_token_stream(&c.ty).to_string();
    let syn::Expr::Struct(value) = &c.expr else {
        panic!("`{konst}` is a struct literal");
    };
    assert_eq!(
        value.path.get_ident().map(|i| i.to_string()),
        Some(ty.clone())
    );
    let fields = value
        .fields
        .iter()
        .map(|f| {
            let syn::Member::Named(name) = &f.member else {
                panic!("a named field");
            };
            let syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Int(i),
                ..
            }) = &f.expr
            else {
                panic!("an integer index");
            };
            (name.to_string(), i.base10_parse().unwrap())
        })
        .collect();
    (ty, fields)
}

/// The strings of the `Plant` impl's constant `konst` (`STATE_NAMES`, `INPUT_NAMES`).
fn names(file: &syn::File, konst: &str) -> Vec<String> {
    let found = file.items.iter().find_map(|item| match item {
        syn::Item::Impl(i) if i.trait_.is_some() => i.items.iter().find_map(|item| match item {
            syn::ImplItem::Const(c) if c.ident == konst => Some(&c.expr),
            _ => None,
        }),
        _ => None,
    });
    let Some(syn::Expr::Array(array)) = found else {
        panic!("`{konst}` in the `Plant` impl");
    };
    array
        .elems
        .iter()
        .map(|e| match e {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) => s.value(),
            _ => panic!("a name"),
        })
        .collect()
}

/// The struct `name` in the plant's module `module`: its visibility there, derives
/// and its fields (each `pub usize` with a doc comment).
fn index_struct(file: &syn::File, module: &str, name: &str) -> (String, Vec<String>) {
    let items = file
        .items
        .iter()
        .find_map(|item| match item {
            syn::Item::Mod(m) if m.ident == module => m.content.as_ref().map(|(_, i)| i),
            _ => None,
        })
        .unwrap_or_else(|| panic!("the module `{module}`"));
    let s = items
        .iter()
        .find_map(|item| match item {
            syn::Item::Struct(s) if s.ident == name => Some(s),
            _ => None,
        })
        .unwrap_or_else(|| panic!("`{name}` in `{module}`"));
    assert!(matches!(s.vis, syn::Visibility::Public(_)));
    let derives = s
        .attrs
        .iter()
        .filter(|a| a.path().is_ident("derive"))
        .map(|a| quote::ToTokens::to_token_stream(&a.meta).to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let fields = s
        .fields
        .iter()
        .map(|f| {
            assert!(matches!(f.vis, syn::Visibility::Public(_)));
            assert_eq!(quote::ToTokens::to_token_stream(&f.ty).to_string(), "usize");
            assert!(
                f.attrs.iter().any(|a| a.path().is_ident("doc")),
                "a doc comment"
            );
            f.ident.as_ref().unwrap().to_string()
        })
        .collect();
    (derives, fields)
}

/// The visibilities of the `use`s that re-export `name` beside the plant.
fn reexports(file: &syn::File, name: &str) -> Vec<String> {
    file.items
        .iter()
        .filter_map(|item| match item {
            syn::Item::Use(u) => {
                let text = quote::ToTokens::to_token_stream(&u.tree).to_string();
                text.contains(name)
                    .then(|| quote::ToTokens::to_token_stream(&u.vis).to_string())
            }
            _ => None,
        })
        .collect()
}

const MOTOR_CART: &str = "
    pub MotorCart {
        params { m: 2.0 }
        state { x, theta: angle, v }
        input { force, thrust: actuator(k = 5.0) }
        dynamics {
            der(x) = v;
            der(theta) = v * theta.cos();
            der(v) = (force + thrust.sin()) / m;
        }
        cost { Q = diag(1.0, 1.0, 1.0); R = diag(1.0, 1.0); dtau = 0.1; }
    }";

#[test]
fn every_state_and_input_has_its_index_by_its_dsl_name() {
    let (file, errors) = expand(MOTOR_CART);
    assert!(errors.is_empty(), "{errors:?}");
    let imp = inherent(&file, "MotorCart");
    let (ty, states) = index_const(imp, "STATE");
    assert_eq!(ty, "MotorCartStates");
    // The actuator state after the declared ones, as in `STATE_NAMES`.
    let expected = [("x", 0), ("theta", 1), ("v", 2), ("thrust", 3)];
    let states_expected: Vec<(String, usize)> =
        expected.iter().map(|&(n, i)| (n.into(), i)).collect();
    assert_eq!(states, states_expected);
    let (ty, inputs) = index_const(imp, "INPUT");
    assert_eq!(ty, "MotorCartInputs");
    // The actuator's command in the place of the input it was declared as.
    assert_eq!(
        inputs,
        [("force".to_string(), 0), ("thrust_cmd".to_string(), 1)]
    );
    // Every index is its name's position in `STATE_NAMES` and `INPUT_NAMES`.
    for (konst, list) in [(&states, "STATE_NAMES"), (&inputs, "INPUT_NAMES")] {
        let names = names(&file, list);
        assert_eq!(names.len(), konst.len());
        for (name, i) in konst {
            assert_eq!(&names[*i], name, "{list}");
        }
    }
    // The structs: in the plant's module, one documented `pub usize` per name,
    // re-exported beside the plant with its visibility.
    for (name, fields) in [("MotorCartStates", &states), ("MotorCartInputs", &inputs)] {
        let (derives, declared) = index_struct(&file, "motor_cart_equations", name);
        assert_eq!(
            derives, "derive (Clone , Copy , Debug , PartialEq , Eq)",
            "{name}"
        );
        let expected: Vec<&String> = fields.iter().map(|(n, _)| n).collect();
        assert_eq!(declared.iter().collect::<Vec<_>>(), expected, "{name}");
        assert_eq!(reexports(&file, name), ["pub"], "{name}");
    }
}

#[test]
fn a_private_plant_s_index_structs_are_private() {
    let (file, errors) = expand(MOTOR_CART.trim_start().trim_start_matches("pub"));
    assert!(errors.is_empty(), "{errors:?}");
    for name in ["MotorCartStates", "MotorCartInputs", "MotorCartParams"] {
        assert_eq!(reexports(&file, name), [""], "{name}");
    }
}

#[test]
fn the_stub_after_an_error_has_the_indices_of_the_names_it_can_tell() {
    // A state declared again as an actuator: the stub's states are `x, thrust, thrust`
    // (as its `STATE_NAMES`); each name is a field once, at its first place.
    let (file, errors) = expand(
        "Bad {
            state { x, thrust }
            input { thrust: actuator(k = 5.0) }
            dynamics { der(x) = -x + thrust + y; der(thrust) = x; }
            cost { Q = diag(1.0, 1.0, 1.0); R = diag(1.0); dtau = 0.1; }
        }",
    );
    assert!(
        errors
            .iter()
            .any(|e| e.starts_with("`thrust` is already declared as a state")),
        "{errors:?}"
    );
    assert!(
        errors.iter().any(|e| e.starts_with("unknown name `y`")),
        "{errors:?}"
    );
    assert_eq!(names(&file, "STATE_NAMES"), ["x", "thrust", "thrust"]);
    let imp = inherent(&file, "Bad");
    let (_, states) = index_const(imp, "STATE");
    assert_eq!(states, [("x".to_string(), 0), ("thrust".to_string(), 1)]);
    let (_, inputs) = index_const(imp, "INPUT");
    assert_eq!(inputs, [("thrust_cmd".to_string(), 0)]);
    let (_, fields) = index_struct(&file, "bad_equations", "BadStates");
    assert_eq!(fields, ["x", "thrust"]);
}
