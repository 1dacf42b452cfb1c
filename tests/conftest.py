"""Every test draws off-screen: the backend is chosen here (and in the CLI), never by the
package at import."""

import matplotlib

matplotlib.use("Agg")
