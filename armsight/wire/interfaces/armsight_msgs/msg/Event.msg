# A progress event of an app (block picked, target changed, ...), published on ~/events.
builtin_interfaces/Time stamp
string app            # the app's name, e.g. "color_sorting"
string event          # what happened, e.g. "placed"
string fields_json    # the event's fields as one JSON object
