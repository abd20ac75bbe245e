"""What the velest_eval.py tests share: velest_eval imported from tools/eval, and check(), which prints each
finding and keeps the failed ones in `failures`, so that one run reports every failure.

    from eval_checks import check, failures, ve
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools" / "eval"))
import velest_eval as ve  # noqa: E402,F401  (re-exported)

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)
