def pytest_configure(config):
    # Debian 12's tornado (under dask.distributed) warns about its own event loop use
    config.addinivalue_line("filterwarnings", "ignore:make_current is deprecated:DeprecationWarning")
