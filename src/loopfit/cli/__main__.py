"""``python -m loopfit.cli``."""

from loopfit.cli import main

if __name__ == "__main__":
    main()
