"""python -I entry_config.py FILE... — the `leaderboard_config` of reference-style entries, read WITHOUT
importing them (for `dpbench import-entries`, docs/icra2025.md).

Each file is parsed with the standard library's `ast` and its module-level statements are walked in order.
An assignment `NAME = EXPR` whose EXPR is made of string, number, boolean and None literals, f-strings,
module-level names assigned so before, `+` of two strings, dicts, lists and tuples binds NAME to its
value; any other assignment to NAME forgets it. The result is `leaderboard_config`'s value as it stands
at the end of the module, a dict of which every value that could not be worked out is reported with the
reason instead.

Prints one JSON object per file, in argument order, as a JSON list:
`{"file": F, "config": {KEY: VALUE, ...}, "unreadable": {KEY: REASON, ...}}` or `{"file": F, "error": TEXT}`.
Uses the standard library only, so that it runs under any Python 3.8+ without the entries' packages.
"""

from __future__ import annotations

import ast
import json
import sys
from typing import Any, Dict, List, Optional, Sequence, Tuple


class Unknown(Exception):
    """An expression whose value cannot be worked out from the source alone."""


def evaluate(node: ast.expr, names: Dict[str, Any]) -> Any:
    """The value of expression `node` with module-level `names`; raises Unknown."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (str, int, float, bool, type(None))):
        return node.value
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id]
        raise Unknown("uses `%s`, which is not a literal assigned at module level before" % node.id)
    if isinstance(node, ast.JoinedStr):
        parts: List[str] = []
        for part in node.values:
            if isinstance(part, ast.FormattedValue):
                if part.conversion not in (-1, None) or part.format_spec is not None:
                    raise Unknown("an f-string field with a conversion or format spec")
                value = evaluate(part.value, names)
                if not isinstance(value, (str, int)) or isinstance(value, bool):
                    raise Unknown("an f-string field that is not a string or an integer")
                parts.append(str(value))
            else:
                parts.append(evaluate(part, names))
        return "".join(parts)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        a, b = evaluate(node.left, names), evaluate(node.right, names)
        if isinstance(a, str) and isinstance(b, str):
            return a + b
        raise Unknown("`+` of values that are not both strings")
    if isinstance(node, (ast.List, ast.Tuple)):
        return [evaluate(e, names) for e in node.elts]
    if isinstance(node, ast.Dict):
        return evaluate_dict(node, names)[0]
    raise Unknown("a %s expression, which is not read without running the file" % type(node).__name__)


def evaluate_dict(node: ast.Dict, names: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, str]]:
    """(dict of the keys whose value is known, {key: reason} of the others); raises Unknown for a key
    that is not a known string."""
    known: Dict[str, Any] = {}
    unknown: Dict[str, str] = {}
    for k, v in zip(node.keys, node.values):
        if k is None:
            raise Unknown("a `**` entry in a dict")
        key = evaluate(k, names)
        if not isinstance(key, str):
            raise Unknown("a dict key that is not a string")
        try:
            known[key] = evaluate(v, names)
            unknown.pop(key, None)
        except Unknown as e:
            known.pop(key, None)
            unknown[key] = str(e)
    return known, unknown


def read(path: str) -> Dict[str, Any]:
    """The result object of one file."""
    try:
        with open(path, "rb") as f:
            source = f.read()
        tree = ast.parse(source, filename=path)
    except SyntaxError as e:
        return {"file": path, "error": "line %s: %s: %s" % (e.lineno, type(e).__name__, e.msg)}
    except (OSError, ValueError) as e:  # unreadable, or not decodable / NUL bytes
        return {"file": path, "error": "%s: %s" % (type(e).__name__, e)}
    names: Dict[str, Any] = {}
    config: Optional[Tuple[Dict[str, Any], Dict[str, str]]] = None
    why = "no module-level `leaderboard_config = {...}`"
    for stmt in tree.body:
        targets: List[ast.expr]
        if isinstance(stmt, ast.Assign):
            targets, value = stmt.targets, stmt.value
        elif isinstance(stmt, ast.AnnAssign) and stmt.value is not None:
            targets, value = [stmt.target], stmt.value
        else:
            continue
        for target in targets:
            if not isinstance(target, ast.Name):
                continue
            if target.id == "leaderboard_config":
                if isinstance(value, ast.Dict):
                    try:
                        config = evaluate_dict(value, names)
                    except Unknown as e:
                        config, why = None, "`leaderboard_config` (line %d): %s" % (stmt.lineno, e)
                else:
                    config, why = None, "`leaderboard_config` (line %d) is not a dict literal" % stmt.lineno
                continue
            try:
                names[target.id] = evaluate(value, names)
            except Unknown:
                names.pop(target.id, None)
    if config is None:
        return {"file": path, "error": why}
    return {"file": path, "config": config[0], "unreadable": config[1]}


def main(argv: Sequence[str]) -> int:
    json.dump([read(p) for p in argv[1:]], sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
