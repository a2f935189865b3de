"""The command lines of ``scripts/``: each module has ``main(argv) -> int`` (argparse, then one
call into the harness); ``scripts/<name>.py`` runs ``iacodwa_bench.commands.<name>.main``."""
