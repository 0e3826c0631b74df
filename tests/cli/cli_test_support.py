"""What the command-line tests in this folder share."""
import importlib
import sys


def import_or_skip(*modules):
    """The named Python modules, with Debian's dist-packages searched too, or exit 77 (ctest's
    "skipped") naming the Debian packages that hold the missing ones. `modules` are
    (module, package) pairs; the modules come back in their order."""
    sys.path.append("/usr/lib/python3/dist-packages")
    loaded, missing = [], []
    for module, package in modules:
        try:
            loaded.append(importlib.import_module(module))
        except ImportError:
            missing.append(f"{module} ({package})")
    if missing:
        print("skipped: needs " + " and ".join(missing))
        sys.exit(77)
    return loaded
