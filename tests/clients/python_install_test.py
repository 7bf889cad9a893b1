"""`pip install ./clients/python` works and installs a package that imports: into a scratch
virtual environment that sees Debian's numpy and websockets (--system-site-packages), built with
Debian's setuptools (--no-build-isolation), so no network is needed."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_pip_installs_the_package_and_it_imports_from_the_venv(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip",
                    str(venv)], check=True, timeout=60)
    py = str(venv / "bin" / "python")
    src = tmp_path / "src"  # a copy: pip's build writes build/ and *.egg-info beside the sources
    subprocess.run(["cp", "-r", os.path.join(ROOT, "clients", "python"), str(src)], check=True)
    # Debian's pip (python3-pip) installing into the venv's interpreter.
    p = subprocess.run([sys.executable, "-m", "pip", "--python", py, "install",
                        "--no-build-isolation", "--no-index", "--no-deps", "-q", str(src)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    p = subprocess.run([py, "-c", "import bodhi_client, importlib.metadata as m; "
                        "print(bodhi_client.__file__); "
                        "print(m.version('bodhi-client') == bodhi_client.__version__); "
                        "print(bodhi_client.Client, bodhi_client.Session, bodhi_client.read_exr)"],
                       capture_output=True, text=True, timeout=60, cwd=str(tmp_path))
    assert p.returncode == 0, p.stderr
    where, version = p.stdout.splitlines()[:2]
    assert where.startswith(str(venv))  # from the venv, not the source tree
    assert version == "True"  # the one version, read by setuptools
