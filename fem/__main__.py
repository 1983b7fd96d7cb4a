import sys

from fem.run import main

sys.exit(main())
