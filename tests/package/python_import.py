"""package.python_import: `import slowfeat` from the installed prefix (argv: prefix, the
package's directory below it) and one step of the twin, from outside the build tree."""

import os
import sys

prefix, site = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(prefix, site))
import slowfeat  # noqa: E402

where = os.path.realpath(slowfeat.__file__)
if not where.startswith(os.path.realpath(prefix) + os.sep):
    sys.exit(f"imported {where}, not the installed package below {prefix}")
env = slowfeat.TwinEnv("primary", seed=1)
obs, info = env.reset()
obs, reward, terminated, truncated, info = env.step(0)
assert obs.shape == (64, 64, 3) and info["step"] == 1
print(f"package.python_import: slowfeat {slowfeat.__version__} from {os.path.dirname(where)}")
