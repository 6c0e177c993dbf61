"""``stickslip explore``: the interactive explorer in the browser (needs the [explore] extra).

compute.py   the views as plain computations on the public API (bounded, typed results)
jobs.py      requests off the event loop, newest first
export.py    a view as PNG, NetCDF and the Python snippet that recomputes it
app.py       the Panel page (imports panel and bokeh)
server.py    starting the server
"""
