# Server tests are added by the server work (see server/).
