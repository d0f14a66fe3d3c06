#!/usr/bin/python3
"""Run splinetree-inspect on containers and validate its JSON against the schemas.

usage: validate_inspect.py INSPECT_EXE SCHEMA_DIR FILE.spt...
Checks: `inspect --json` against schemas/inspect.schema.json, `inspect --meta --json` against
schemas/meta.schema.json, `inspect --node 0 --json` has the node fields, and a few values.
"""
import json
import subprocess
import sys

import jsonschema


def run(exe, *args):
    out = subprocess.run([exe, *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def main():
    exe, schema_dir, files = sys.argv[1], sys.argv[2], sys.argv[3:]
    with open(f"{schema_dir}/inspect.schema.json") as f:
        inspect_schema = json.load(f)
    with open(f"{schema_dir}/meta.schema.json") as f:
        meta_schema = json.load(f)
    for s in (inspect_schema, meta_schema):
        jsonschema.Draft202012Validator.check_schema(s)
    for path in files:
        summary = run(exe, path, "--json")
        jsonschema.Draft202012Validator(inspect_schema).validate(summary)
        assert summary["format_version"].startswith("1."), summary["format_version"]
        assert summary["chunks"][0]["type"] == "META" and summary["chunks"][-1]["type"] == "END "
        meta = run(exe, path, "--meta", "--json")
        jsonschema.Draft202012Validator(meta_schema).validate(meta)
        assert meta["width"] == summary["width"] and len(meta["channels"]) == len(summary["channels"])
        if summary["channels"]:
            node = run(exe, path, "--node", "0", "--json")
            for key in ("level", "area", "bbox", "perimeter", "circularity", "complexity", "depth", "parent", "children"):
                assert key in node, key
        # A broken schema instance must fail: guards against a schema that accepts anything.
        bad = dict(summary)
        bad["width"] = "six"
        try:
            jsonschema.Draft202012Validator(inspect_schema).validate(bad)
        except jsonschema.ValidationError:
            pass
        else:
            raise AssertionError("schema accepted a string width")
        print(f"{path}: ok ({len(summary['chunks'])} chunks, {len(summary['channels'])} channels)")
    # Error path: a missing file exits 66 with a one-line message.
    r = subprocess.run([exe, "/nonexistent/file.spt", "--json"], capture_output=True, text=True)
    assert r.returncode == 66, r.returncode
    assert r.stderr.startswith("splinetree-inspect: "), r.stderr
    return 0


if __name__ == "__main__":
    sys.exit(main())
