#!/usr/bin/env python3
"""Writes the wplang_fuzz seeds that are too big to commit: deep nesting, long
chains and extreme numbers (the crashes of the ground issue, §6), each under
1 MiB (scripts/test.sh runs wplang_fuzz with -max_len=1048576). Also writes
each `# expr: ...` line of the given .wp files (the golden cases) as a seed of
its own, since the expression mode sees only the comment otherwise.

usage: make_wplang_seeds.py OUT_DIR [FILE.wp ...]   (deterministic: no randomness)
"""
import pathlib
import sys

MAX_BYTES = 1 << 20


def seeds():
    nots = "not " * 30000
    yield "not_30000", f"plan p {{ when {nots}localized(); start: -> done; }}\n"
    yield "not_paren_30000", "plan p { when " + "not (" * 15000 + "localized()" + ")" * 15000 + "; start: -> done; }\n"
    ands = " and ".join(["localized()"] * 30000)
    ors = " or ".join(["floor_found()"] * 30000)
    yield "plan_when_and_30000", f"plan p {{ when {ands}; start: -> done; }}\n"
    yield "plan_if_or_30000", f"plan p {{ start: if {ors} -> done else -> done; }}\n"
    yield "goal_when_or_30000", f"plan p {{ start: -> done; }}\ngoal g priority 1 achieve p when {ors};\n"
    yield "query_where_and_30000", "query q = e wr R2 where " + " and ".join(["area > 1"] * 30000) + ";\n"
    yield "cond_mixed_20000", "plan p { when " + " or ".join(
        f"not localized() and distance_to_wall() < {i} m" for i in range(5000)) + "; start: -> done; }\n"
    yield "paren_cond_30000", "plan p { when " + "(" * 30000 + "localized()" + ")" * 30000 + "; start: -> done; }\n"
    # Else-if chains: 50k unknown skills (the parser's depth), 20k real ones (every back end).
    yield "else_if_50000", "plan p { start: " + "if a -> done else " * 50000 + "-> done; }\n"
    text = "plan p { start: " + "".join(f"if localized() -> s{i} else " for i in range(15000)) + "-> done;\n"
    text += "".join(f" s{i}: -> done;\n" for i in range(15000)) + "}\n"
    yield "else_if_states_15000", text
    wr = " wr Z2" * 8000
    yield "expr_wr_z2_8000", "e" + wr
    yield "shape_wr_z2_8000", f"shape s = e{wr};\n"
    yield "shape_wr_mixed_5000", "shape s = e" + "".join(f" wr {g}" for g in ["Z2", "R", "Z3", "O", "T", "R2", "Z4"] * 700) + ";\n"
    yield "brackets_20000", "shape s = " + "[" * 20000 + "R" + "]" * 20000 + ";\n"
    yield "expr_brackets_20000", "[" * 20000 + "R x R" + "]" * 20000
    yield "product_20000", "shape s = [" + " x ".join(["R"] * 20000) + "];\n"
    yield "value_brackets_20000", "shape s = e{at: " + "[" * 20000 + "0" + "]" * 20000 + "} wr R;\n"
    yield "value_parens_20000", "shape s = e{at: " + "(" * 20000 + "0" + ")" * 20000 + "} wr R;\n"
    yield "braces_20000", "shape s = e" + "{" * 20000 + "}" * 20000 + ";\n"
    # Poses: defined by themselves, in a long cycle, and in a long chain that ends.
    yield "pose_self", "robot r { sensor k : depth { mount: r.k.mount; } }\nbelief b : POSE = r.k.mount;\n"
    n = 5000
    text = "robot r {\n" + "".join(f"  sensor s{i} : depth {{ mount: r.s{(i + 1) % n}.mount; }}\n" for i in range(n)) + "}\n"
    yield "pose_cycle_5000", text + "belief b : POSE = r.s0.mount;\n"
    text = "robot r {\n" + "".join(
        f"  sensor s{i} : depth {{ mount: rot_x(1 deg) then r.s{i + 1}.mount; }}\n" for i in range(n - 1))
    yield "pose_chain_5000", text + f"  sensor s{n - 1} : depth {{ mount: identity; }}\n}}\nbelief b : POSE = r.s0.mount;\n"
    yield "pose_then_20000", "belief b : POSE = " + " then ".join(["rot_z(1 deg)"] * 20000) + ";\n"
    # Counts, orders, exponents, units, steps (NaN and infinite ones included).
    yield "count_huge", "shape s = e wr T{count: 999999999999999999} wr R;\n"
    yield "count_expr_huge", "e wr T{count: 999999999999999999, step: 1e-300 m}"
    yield "count_frac", "shape s = e wr T{count: 2.5} wr Z2{count: -1} wr R{count: 1e308};\n"
    yield "order_huge", "shape s = e wr Z999999999999999999 wr Z1000001 wr Z1000000 wr Z₉₉₉₉₉₉;\n"
    yield "exponents", ("shape s = e{at: (1e308, -1e-307, 0.5e3) cm} wr R{range: [0, 1e3 mm], step: 5e-1 cm}"
                        " wr O{radius: 1e-300 m, step: 1e-6 deg} wr Z2{range: [-1e308 m, 1e308 m]};\n")
    yield "exponents_bad", "shape s = e{at: (1e309, 1e-400, 1e, 1.e3, 1e+, 0x1f, 0b101, 1234567890123456789)} wr R;\n"
    yield "units", ("shape s = e{at: (1 m, 2 cm, 3 mm)} wr R{range: [0, 90°]} wr O{range: [0, 3.14 rad], step: 45 deg}"
                    " wr Z4{angle: 90 deg} wr R2{step: 1 cm};\n")
    yield "steps_nan", ("shape a = e wr R{range: [0, 1 m], step: inf};\nshape b = e wr O{step: 0 deg};\n"
                        "shape c = e wr R{range: [0, inf], step: 1e-308 m};\nshape d = e wr R2{step: -1 m};\n"
                        "shape f = e wr O{step: inf deg, radius: inf};\n")
    yield "points_many", "shape s = e wr R{range: [0, 1e9 m], step: 1e-9 m} wr Z1000000 wr O{step: 1e-6 rad};\n"
    yield "bn_large", "shape s = e" + " wr Z1000" * 3 + " wr R;\n"
    yield "trace_many", ("robot r { base b : differential { axle: 0.3 m; } }\nplan p { start: trace e wr Z1000000 wr R{range: [0, 1 m],"
                         " step: 1e-9 m} with b -> done; }\n")
    yield "wpcs_long", 'wpcs w = "' + "Z2" * 20000 + "R;" + "R;" * 20000 + '";\n'
    yield "string_long", 'import "' + "a/" * 100000 + '";\nshape s = e;\n'
    yield "import_devzero", 'import "/dev/zero";\nimport "/etc/passwd";\nimport ".";\nshape s = e;\n'
    yield "states_20000", "plan p {\n" + "".join(f" s{i}: -> s{i + 1};\n" for i in range(20000)) + " s20000: -> done;\n}\n"
    yield "decls_20000", "".join(f"shape s{i} = e wr Z{i % 97 + 1};\n" for i in range(20000))


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for name, text in seeds():
        data = text.encode()
        assert len(data) <= MAX_BYTES, (name, len(data))
        (out / f"deep_{name}.wp").write_bytes(data)
    expressions = 0
    for path in sys.argv[2:]:
        for line in pathlib.Path(path).read_text(encoding="utf-8", errors="replace").splitlines():
            if line.startswith("# expr: "):
                (out / f"expr_{pathlib.Path(path).stem}.wp").write_text(line[len("# expr: "):], encoding="utf-8")
                expressions += 1
    print(f"wplang seeds: {sum(1 for _ in seeds())} deep, {expressions} expressions in {out}")


if __name__ == "__main__":
    main()
