"""The shipped vehicle files (data only: ``<name>.toml``, read by :func:`fxtsym.scenarios.vehicles.load_vehicle`)."""
