import sys

from cell.cli.main import main

sys.exit(main())
