"""templates/plugin-python: what `vlnbound plugins new NAME --kind KIND --lang python` writes,
filled in here as the CLI fills it, must pass its own tests with the SDK found by the
template's fallback (not installed, not on PYTHONPATH)."""

import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import support

TEMPLATES = support.REPO / "templates" / "plugin-python"
KINDS = ("perception", "planner", "navigator", "vocabulary")
COMMAND = 'command = ["python3", "plugin.py"]'
IDEAL = '[[arms.perception]]\nplugin = "ideal-masking"\nparams = { retention = 1.0 }\n'


def arms(kind: str, name: str) -> str:
    """The experiment's arms for a plugin of `kind` (the Rust scaffold's, with `command`)."""
    if kind == "perception":
        return (f'\n# The ideal bound, then the plugin, on the same episodes.\n[[arms]]\nname = "ideal"\n{IDEAL}\n'
                f'[[arms]]\nname = "{name}"\nrole = "real"\n[[arms.perception]]\n{COMMAND}\n')
    if kind == "planner":
        return (f'\n# The built-in landmark planner, then the plugin, on the same episodes.\n[[arms]]\nname = "landmark"\n'
                f'{IDEAL}\n[[arms]]\nname = "{name}"\nplanner = {{ {COMMAND} }}\n{IDEAL}')
    if kind == "navigator":
        return (f'\n# A navigator serves every arm of an experiment.\n[navigator]\n{COMMAND}\n\n'
                f'[[arms]]\nname = "ideal"\n{IDEAL}')
    return (f'\n# The plugin maps this arm\'s detections; instruction words keep the experiment\'s mapper.\n'
            f'[[arms]]\nname = "{name}"\nvocabulary = {{ {COMMAND} }}\n{IDEAL}')


def scaffold(kind: str, name: str, out: Path) -> None:
    """Writes the project as the CLI does: the files and their placeholders."""
    def fill(text: str) -> str:
        for k, v in {"name": name, "kind": kind, "sdk_path": str(support.SDK), "sdk_version": "0.1.0",
                     "arms": arms(kind, name)}.items():
            text = text.replace("{{" + k + "}}", v)
        return text

    files = {"plugin.py": f"{kind}.py", "test_plugin.py": f"test_{kind}.py", f"{name}.plugin.toml": "plugin.toml.in",
             "experiment.toml": "experiment.toml.in", "README.md": "README.md.in"}
    for dest, src in files.items():
        (out / dest).write_text(fill((TEMPLATES / src).read_text()))


class TemplateTests(unittest.TestCase):
    def test_every_kind_scaffolds_a_plugin_that_passes_its_tests(self):
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        for kind in KINDS:
            with self.subTest(kind=kind), tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp)
                name = f"my-{kind}"
                scaffold(kind, name, out)
                for f in out.iterdir():
                    self.assertNotIn("{{", f.read_text(), f"{f.name}: a placeholder is left")
                r = subprocess.run([sys.executable, "-m", "unittest", "-v"], cwd=out, env=env,
                                   capture_output=True, text=True, timeout=120)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                self.assertRegex(r.stderr, r"Ran [1-9]\d* tests?")
                if sys.version_info >= (3, 11):
                    import tomllib

                    exp = tomllib.loads((out / "experiment.toml").read_text())
                    self.assertEqual(exp["experiment"]["name"], name)
                    self.assertEqual(tomllib.loads((out / f"{name}.plugin.toml").read_text())["command"],
                                     ["python3", "plugin.py"])

    def test_the_template_files_are_all_used(self):
        used = {f"{k}.py" for k in KINDS} | {f"test_{k}.py" for k in KINDS} | {
            "plugin.toml.in", "experiment.toml.in", "README.md.in"}
        present = {p.name for p in TEMPLATES.iterdir() if p.is_file() and p.name != ".gitignore"}
        self.assertEqual(present, used)


if __name__ == "__main__":
    unittest.main()
