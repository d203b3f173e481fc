"""Fill the generated sections of README.md between their BEGIN/END markers.

  scripts/with-env.sh python scripts/update_readme.py          # rewrite README.md
  scripts/with-env.sh python scripts/update_readme.py --check  # exit 1 if it is out of date
Sections: the parameter tables (from the nodes' SPECS), the fault table (tests/FAULTS.md) and the
benchmark section (bench/README.md).
"""
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / 'scripts'))
from param_tables import tables  # noqa: E402


def _file(path):
    p = REPO / path
    return p.read_text().strip() if p.exists() else f'(see {path})'


SECTIONS = {
    'PARAMETER TABLES': lambda: tables().strip(),
    'FAULT TABLE': lambda: _file('tests/FAULTS.md'),
    'BENCH': lambda: _file('bench/README.md'),
}


def render(text):
    for key, make in SECTIONS.items():
        pattern = re.compile(rf'(<!-- BEGIN {key}[^>]*-->\n).*?(<!-- END {key} -->)', re.S)
        if not pattern.search(text):
            raise SystemExit(f'README.md has no <!-- BEGIN {key} --> ... <!-- END {key} --> markers')
        text = pattern.sub(lambda m: m.group(1) + make() + '\n' + m.group(2), text)
    return text


def main(argv):
    readme = REPO / 'README.md'
    old = readme.read_text()
    new = render(old)
    if '--check' in argv:
        if new != old:
            print('README.md is out of date: run scripts/with-env.sh python scripts/update_readme.py')
            return 1
        return 0
    readme.write_text(new)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
