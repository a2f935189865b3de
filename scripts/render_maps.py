"""Draw the shipped maps and refresh the catalogue table in maps/README.md.

Usage::

    python scripts/render_maps.py            # pictures maps/img/<name>.png + README table
    python scripts/render_maps.py --rebuild  # first regenerate the generated maps
    python scripts/render_maps.py --check    # exit 1 if files are stale (writes nothing)

The generated maps are ``paper_50x50`` (:func:`iacodwa_gym.maps.shipped.paper_50x50_map`) and
``indoor_lab`` (:func:`iacodwa_gym.maps.shipped.write_indoor_lab`); both are seeded, so a
rebuild reproduces the committed files.
"""

from iacodwa_bench.commands.render_maps import main

if __name__ == "__main__":
    raise SystemExit(main())
