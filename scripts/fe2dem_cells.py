# Cell fields of an fe2dem solution-NNNNN.pvtu, read with VTK (Debian python3-vtk9), for the scripts
# cell-map and shear-band. deal.II writes cell fields as point data, constant per cell.
import math
import sys

try:
    import vtk
except ImportError:
    sys.exit("needs VTK for Python (apt-get install python3-vtk9)")


def symmetric_eigenvalues(a11, a22, a33, a12, a13, a23):
    """Eigenvalues of a symmetric 3 x 3 matrix in ascending order, closed form (Smith 1961, Commun. ACM
    4(4) 168: the trigonometric solution of the characteristic cubic), so that no numpy is needed."""
    off = a12 * a12 + a13 * a13 + a23 * a23
    q = (a11 + a22 + a33) / 3
    p2 = (a11 - q) ** 2 + (a22 - q) ** 2 + (a33 - q) ** 2 + 2 * off
    if p2 <= 1e-300 * (1 + q * q):
        return [q, q, q]
    p = math.sqrt(p2 / 6)
    b11, b22, b33 = (a11 - q) / p, (a22 - q) / p, (a33 - q) / p
    b12, b13, b23 = a12 / p, a13 / p, a23 / p
    det = b11 * (b22 * b33 - b23 * b23) - b12 * (b12 * b33 - b23 * b13) + b13 * (b12 * b23 - b22 * b13)
    phi = math.acos(max(-1.0, min(1.0, det / 2))) / 3
    largest = q + 2 * p * math.cos(phi)
    smallest = q + 2 * p * math.cos(phi + 2 * math.pi / 3)
    return sorted([smallest, 3 * q - largest - smallest, largest])


class Cells:
    """The cells of a .pvtu (all parallel pieces): centres, areas and per-cell field values."""

    def __init__(self, filename):
        reader = vtk.vtkXMLPUnstructuredGridReader()
        reader.SetFileName(filename)
        # a rank without cells writes an empty piece, which VTK reports as an error; checked below instead
        vtk.vtkObject.GlobalWarningDisplayOff()
        reader.Update()
        vtk.vtkObject.GlobalWarningDisplayOn()
        self.filename = filename
        self.grid = reader.GetOutput()
        if self.grid.GetNumberOfCells() == 0:
            sys.exit("no cells in " + filename)
        self.points = self.grid.GetPointData()
        bounds = self.grid.GetBounds()
        self.dim = 3 if bounds[5] > bounds[4] else 2
        self.centres, self.sizes = [], []  # (x, y) in 2D, (x, y, z) in 3D
        for c in range(self.grid.GetNumberOfCells()):
            b = self.grid.GetCell(c).GetBounds()
            self.centres.append(tuple(0.5 * (b[2 * k] + b[2 * k + 1]) for k in range(self.dim)))
            self.sizes.append(tuple(b[2 * k + 1] - b[2 * k] for k in range(self.dim)))

    def names(self):
        return [self.points.GetArrayName(k) for k in range(self.points.GetNumberOfArrays())]

    def values(self, name):
        """The cell means of a point field."""
        array = self.points.GetArray(name)
        if array is None:
            sys.exit("no field '%s' in %s; there are: %s" % (name, self.filename, ", ".join(self.names())))
        out = []
        for c in range(self.grid.GetNumberOfCells()):
            ids = self.grid.GetCell(c).GetPointIds()
            out.append(sum(array.GetValue(ids.GetId(k)) for k in range(ids.GetNumberOfIds())) / ids.GetNumberOfIds())
        return out

    def strain_from_displacement(self):
        """Per output cell, the symmetric part of the gradient of the linear least-squares fit of the
        'displacement' at its points (a parallelogram's mean gradient), or None without that field.
        deal.II writes a Q2 cell as 2^dim sub-cells: this strain resolves half a cell, where the cell
        means of the strain field are constant over the whole cell."""
        array = self.points.GetArray("displacement")
        if array is None or array.GetNumberOfComponents() < self.dim:
            return None
        pts = self.grid.GetPoints()
        names = ("xx", "yy", "xy") if self.dim == 2 else ("xx", "yy", "zz", "xy", "xz", "yz")
        out = {k: [] for k in names}
        n = self.dim + 1
        for c in range(self.grid.GetNumberOfCells()):
            ids = self.grid.GetCell(c).GetPointIds()
            rows = [(1.0,) + pts.GetPoint(ids.GetId(k))[:self.dim] for k in range(ids.GetNumberOfIds())]
            us = [array.GetTuple(ids.GetId(k))[:self.dim] for k in range(ids.GetNumberOfIds())]
            # normal equations (X^T X) [a; G^T] = X^T U, by Gauss-Jordan elimination
            m = [[sum(r[i] * r[j] for r in rows) for j in range(n)] +
                 [sum(r[i] * u[d] for r, u in zip(rows, us)) for d in range(self.dim)] for i in range(n)]
            for i in range(n):
                pivot = max(range(i, n), key=lambda k: abs(m[k][i]))
                m[i], m[pivot] = m[pivot], m[i]
                for k in range(n):
                    if k != i:
                        f = m[k][i] / m[i][i]
                        m[k] = [a - f * b for a, b in zip(m[k], m[i])]
            grad = [[m[1 + j][n + d] / m[1 + j][1 + j] for j in range(self.dim)] for d in range(self.dim)]  # du_d/dx_j
            axis = {"x": 0, "y": 1, "z": 2}
            for k in names:
                a, b = axis[k[0]], axis[k[1]]
                out[k].append(0.5 * (grad[a][b] + grad[b][a]))
        return out

    def maximum_shear_strain(self):
        """gamma = e_max - e_min, the diameter of the largest Mohr circle of strain: in 2D
        sqrt((e_xx - e_yy)^2 + 4 e_xy^2), in 3D from the principal strains. From the displacement where
        the file has it (strain_from_displacement), else from the cell means of the strain field."""
        from_u = self.strain_from_displacement()
        get = (lambda k: from_u[k]) if from_u else (lambda k: self.values("strain_" + k))
        if self.dim == 2:
            exx, eyy, exy = get("xx"), get("yy"), get("xy")
            return [math.sqrt((a - b) ** 2 + 4 * c * c) for a, b, c in zip(exx, eyy, exy)]
        e = {k: get(k) for k in ("xx", "yy", "zz", "xy", "xz", "yz")}
        out = []
        for c in range(len(self.centres)):
            principal = symmetric_eigenvalues(e["xx"][c], e["yy"][c], e["zz"][c], e["xy"][c], e["xz"][c], e["yz"][c])
            out.append(principal[-1] - principal[0])
        return out

    def field(self, name=None):
        """(label, values): the named field, or the maximum shear strain."""
        if name:
            return name, self.values(name)
        return "maximum shear strain", self.maximum_shear_strain()
