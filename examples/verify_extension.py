"""The five independent checks of a fictitious-joint extension on a smooth test motion.

Inverse dynamics of the original vs the extended model, Pinocchio's data.f oracle,
forward-dynamics replay, subtree force balance and the index-1 DAE of the paper's eq. 24.

Run: python examples/verify_extension.py
"""

import fictload

table = fictload.load_table(fictload.model_path("planar3r"))
original = fictload.model_from_table(table)
extended = fictload.model_from_table(table, [fictload.FictitiousRequest("j3", ("fx", "fy"))])
pull = [fictload.ExternalLoad("j3_link", force=(-10000.0, 0.0, 0.0))]

motion = fictload.sine_motion(original.lower, original.upper, 2.0)
checks = fictload.Verifier(original, extended, pull).run(motion, 2.0)
for check in checks:
    print(check.line())
raise SystemExit(0 if all(c.passed for c in checks) else 1)
