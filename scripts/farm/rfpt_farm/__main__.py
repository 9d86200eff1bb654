import sys

from rfpt_farm.cli import main

sys.exit(main(sys.argv[1:]))
