import sys

from armsight.cli.main import main

sys.exit(main())
